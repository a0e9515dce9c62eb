#include "images.h"
#include "error.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <cstdio>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <unistd.h>

namespace slc {

static void make_parent(const std::string& path) {
  std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
}

void write_exr(const std::string& path, int width, int height, const std::vector<float>& rgba) {
  make_parent(path);
  std::string tmp = fmt::format("{}.{}.tmp", path, getpid());  // unique per process: writers may share a folder
  try {
    Imf::Header header(width, height);
    Imf::FrameBuffer frame;
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) {
      header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
      frame.insert(names[c], Imf::Slice(Imf::FLOAT, (char*)(rgba.data() + c), 16, size_t(16) * width));
    }
    Imf::OutputFile file(tmp.c_str(), header);
    file.setFrameBuffer(frame);
    file.writePixels(height);
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    throw Error(fmt::format("{}: cannot write the image: {}", path, e.what()));
  }
  std::filesystem::rename(tmp, path);
}

std::vector<float> read_exr(const std::string& path, int& width, int& height) {
  try {
    Imf::InputFile file(path.c_str());
    Imath::Box2i window = file.header().dataWindow();
    width = window.max.x - window.min.x + 1;
    height = window.max.y - window.min.y + 1;
    std::vector<float> rgba(size_t(width) * height * 4, 1.0f);
    Imf::FrameBuffer frame;
    const char* names[4] = {"R", "G", "B", "A"};
    char* base = (char*)(rgba.data()) - (size_t(window.min.x) + size_t(window.min.y) * width) * 16;
    for (int c = 0; c < 4; ++c)
      frame.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * 4, 16, size_t(16) * width, 1, 1, c == 3 ? 1.0 : 0.0));
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);
    return rgba;
  } catch (const std::exception& e) {
    throw Error(fmt::format("{}: cannot read the image: {}", path, e.what()));
  }
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  make_parent(path);
  std::string tmp = fmt::format("{}.{}.tmp", path, getpid());  // unique per process: writers may share a folder
  {
    std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
    file << contents;
    file.flush();
    if (!file) {
      std::remove(tmp.c_str());
      throw Error(fmt::format("{}: cannot write", path));
    }
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace slc
