// Frame output: animated GIF (giflib), PNG (libpng), MP4 through ffmpeg when installed.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "view/render.h"

namespace foos {

// Colour quantisation for GIF: a 256-entry global palette fitted to the first frame with
// giflib's median cut (GifQuantizeBuffer) into 240 entries plus 16 fixed colours (overlay
// text, team colours, black, white), and a 32x32x32 lookup table from 5-bit RGB to the
// nearest palette entry, used for every frame.
class GifPalette {
 public:
  explicit GifPalette(const Image& first_frame);
  // Palette index of every pixel.
  std::vector<uint8_t> quantize(const Image& img) const;
  const std::vector<uint8_t>& colors() const { return rgb_; }  // 256 * 3

 private:
  std::vector<uint8_t> rgb_;
  std::vector<uint8_t> lut_;  // 32768 entries
};

// Writes an animated, looping GIF frame by frame. GIF delays are centiseconds, so the
// frame delays alternate (e.g. 3, 3, 4 cs at 30 fps) to keep the average rate exact.
// Browsers treat delays under 2 cs as 10 cs, so fps is limited to 50.
class GifWriter {
 public:
  GifWriter(const std::string& path, int width, int height, double fps);
  ~GifWriter();
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;
  void add_frame(const Image& img);
  void close();  // also called by the destructor; throws on write errors
  int frames() const { return frames_; }
  const GifPalette* palette() const { return palette_.get(); }

 private:
  std::string path_;
  int width_, height_;
  double fps_;
  void* gif_ = nullptr;  // GifFileType*
  std::unique_ptr<GifPalette> palette_;
  int frames_ = 0;
  double time_cs_ = 0;  // ideal end time of the frames written so far
  long written_cs_ = 0;
};

// Decodes every frame of a GIF into RGB images (tests, the report's checks).
std::vector<Image> read_gif(const std::string& path, int* delay_cs_sum = nullptr);

void write_png(const std::string& path, const Image& img);
Image read_png(const std::string& path);

// Pipes raw RGB frames into ffmpeg (H.264 in an MP4). Throws when ffmpeg is not on PATH.
class Mp4Writer {
 public:
  Mp4Writer(const std::string& path, int width, int height, double fps);
  ~Mp4Writer();
  void add_frame(const Image& img);
  void close();

 private:
  std::string path_;
  FILE* pipe_ = nullptr;
};
bool ffmpeg_available();

}  // namespace foos
