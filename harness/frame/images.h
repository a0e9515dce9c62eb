// OpenEXR images and atomic file writes: a reader never sees a half-written file.
#pragma once
#include <string>
#include <vector>

namespace slc {

// RGBA: 4 floats per pixel, rows from the top; the EXR holds R, G, B, A as 32-bit float
// (A: 1 where the pixel has geometry).
void write_exr(const std::string& path, int width, int height, const std::vector<float>& rgba);
std::vector<float> read_exr(const std::string& path, int& width, int& height);
// Writes to PATH.tmp, then renames over PATH.
void write_file_atomic(const std::string& path, const std::string& contents);

}  // namespace slc
