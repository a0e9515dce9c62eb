"""One document written as HTML and Markdown at once: report.html embeds every image (base64 PNG
data URIs, inline CSS); report.md refers to the same PNGs, written beside it."""
import base64
import html
from pathlib import Path


class Img:
    def __init__(self, data, name, alt, width=None):
        self.data, self.name, self.alt, self.width = data, name, alt, width


CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: .9em; }
th, td { border: 1px solid #ccc; padding: .25em .5em; text-align: right; vertical-align: top; }
th { background: #f0f0f0; } td.t, th.t { text-align: left; }
table.grid { table-layout: fixed; width: 100%; } table.grid td { text-align: center; font-size: .8em; }
table.grid img { max-width: 100%; height: auto; }
img.px { image-rendering: pixelated; }
figure { display: inline-block; margin: .5em 1em .5em 0; } figcaption { font-size: .85em; color: #555; }
p.note { color: #666; font-style: italic; } code { background: #f4f4f4; padding: 0 .2em; }
"""

# Marks every image as loaded or broken (data-loaded="1"/"0") and counts them on <body>; the
# tests read this back from a headless browser.
CHECK_SCRIPT = """
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; ++i) {
    var good = imgs[i].complete && imgs[i].naturalWidth > 0;
    imgs[i].setAttribute('data-loaded', good ? '1' : '0');
    if (good) ++ok;
  }
  document.body.setAttribute('data-images', String(imgs.length));
  document.body.setAttribute('data-images-ok', String(ok));
});
"""


class Doc:
    def __init__(self, folder):
        self.folder, self.html, self.md, self.names = Path(folder), [], [], set()

    def _file(self, img):
        name, n = img.name, 2
        while name in self.names:
            name = f"{Path(img.name).stem}-{n}.png"
            n += 1
        self.names.add(name)
        (self.folder / name).write_bytes(img.data)
        return name

    def _html_img(self, img):
        b64 = base64.b64encode(img.data).decode()
        style = f' class="px" style="width:{img.width}px"' if img.width else ""
        return f'<img src="data:image/png;base64,{b64}" alt="{html.escape(img.alt)}"{style}>'

    def h1(self, text):
        self.html.append(f"<h1>{html.escape(text)}</h1>")
        self.md.append(f"# {text}\n")

    def h2(self, text, anchor):
        self.html.append(f'<h2 id="{anchor}">{html.escape(text)}</h2>')
        self.md.append(f"## {text}\n")

    def h3(self, text):
        self.html.append(f"<h3>{html.escape(text)}</h3>")
        self.md.append(f"### {text}\n")

    def p(self, text, note=False):
        cls = ' class="note"' if note else ""
        self.html.append(f"<p{cls}>{html.escape(text)}</p>")
        self.md.append(f"{'_' + text + '_' if note else text}\n")

    def absent(self, text):
        self.p(text, note=True)

    def figure(self, img, caption):
        name = self._file(img)
        self.html.append(f"<figure>{self._html_img(img)}<figcaption>{html.escape(caption)}</figcaption></figure>")
        self.md.append(f"![{img.alt}]({name})\n\n{caption}\n")

    def table(self, headers, rows, cls="", text_cols=()):
        def cell_html(c):
            if isinstance(c, Img):
                return self._html_img(c) + f"<br>{html.escape(c.alt)}"
            return html.escape(str(c))

        def cell_md(c):
            if isinstance(c, Img):
                return f"![{c.alt}]({self._file(c)})<br>{c.alt}"
            return str(c).replace("|", "\\|")

        out = [f'<table class="{cls}">' if cls else "<table>", "<tr>"]
        out += [f'<th class="{"t" if i in text_cols else ""}">{html.escape(h)}</th>' for i, h in enumerate(headers)]
        out.append("</tr>")
        md = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
        for row in rows:
            out.append("<tr>" + "".join(f'<td class="{"t" if i in text_cols else ""}">{cell_html(c)}</td>'
                                        for i, c in enumerate(row)) + "</tr>")
            md.append("| " + " | ".join(cell_md(c) for c in row) + " |")
        out.append("</table>")
        self.html.append("\n".join(out))
        self.md.append("\n".join(md) + "\n")

    def write(self, title):
        page = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
                f"<style>{CSS}</style><script>{CHECK_SCRIPT}</script></head><body>\n" + "\n".join(self.html) +
                "\n</body></html>\n")
        (self.folder / "report.html").write_text(page)
        (self.folder / "report.md").write_text("\n".join(self.md))
