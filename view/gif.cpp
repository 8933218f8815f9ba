#include "view/gif.h"

#include <fcntl.h>
#include <fmt/core.h>
#include <gif_lib.h>
#include <png.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace foos {

namespace {

// Fixed entries kept whatever the first frame holds: overlay text, banner, both teams,
// the ball, black and white.
constexpr uint8_t kFixed[16][3] = {
    {0, 0, 0},       {255, 255, 255}, {240, 240, 240}, {255, 220, 60},
    {80, 80, 80},    {160, 160, 160}, {220, 60, 50},   {60, 90, 235},
    {250, 248, 236}, {40, 40, 40},    {120, 120, 120}, {200, 200, 200},
    {255, 0, 0},     {0, 160, 0},     {0, 0, 255},     {30, 32, 36},
};

std::string gif_error(int code) {
  const char* s = GifErrorString(code);
  return s ? s : fmt::format("giflib error {}", code);
}

}  // namespace

GifPalette::GifPalette(const Image& f) : rgb_(256 * 3, 0), lut_(32768, 0) {
  const size_t n = size_t(f.width) * size_t(f.height);
  std::vector<GifByteType> r(n), g(n), b(n), out(n);
  for (size_t i = 0; i < n; ++i)
    r[i] = f.rgb[3 * i], g[i] = f.rgb[3 * i + 1], b[i] = f.rgb[3 * i + 2];
  int size = 240;
  std::vector<GifColorType> map(256);
  if (n == 0 || GifQuantizeBuffer(unsigned(f.width), unsigned(f.height), &size, r.data(), g.data(),
                                  b.data(), out.data(), map.data()) != GIF_OK) {
    size = 0;  // fall back to the fixed colours plus a grey ramp
  }
  int k = 0;
  for (; k < size && k < 240; ++k) {
    rgb_[3 * k] = map[size_t(k)].Red, rgb_[3 * k + 1] = map[size_t(k)].Green,
             rgb_[3 * k + 2] = map[size_t(k)].Blue;
  }
  for (; k < 240; ++k) rgb_[3 * k] = rgb_[3 * k + 1] = rgb_[3 * k + 2] = uint8_t(k);
  for (int j = 0; j < 16; ++j)
    for (int c = 0; c < 3; ++c) rgb_[3 * (240 + j) + c] = kFixed[j][c];
  for (int q = 0; q < 32768; ++q) {
    const int qr = ((q >> 10) & 31) * 255 / 31, qg = ((q >> 5) & 31) * 255 / 31,
              qb = (q & 31) * 255 / 31;
    int best = 0, best_d = std::numeric_limits<int>::max();
    for (int e = 0; e < 256; ++e) {
      const int dr = qr - rgb_[3 * e], dg = qg - rgb_[3 * e + 1], db = qb - rgb_[3 * e + 2];
      // Weighted distance (green counts most, as the eye's sensitivity).
      const int d = 3 * dr * dr + 4 * dg * dg + 2 * db * db;
      if (d < best_d) best_d = d, best = e;
    }
    lut_[size_t(q)] = uint8_t(best);
  }
}

std::vector<uint8_t> GifPalette::quantize(const Image& img) const {
  const size_t n = size_t(img.width) * size_t(img.height);
  std::vector<uint8_t> idx(n);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = &img.rgb[3 * i];
    idx[i] = lut_[size_t(((p[0] >> 3) << 10) | ((p[1] >> 3) << 5) | (p[2] >> 3))];
  }
  return idx;
}

GifWriter::GifWriter(const std::string& path, int width, int height, double fps)
    : path_(path), width_(width), height_(height), fps_(fps) {
  if (!(fps > 0 && fps <= 50)) {
    throw std::invalid_argument(fmt::format(
        "{}: GIF frame rate {} is outside (0, 50] (browsers slow down faster GIFs); use PNG "
        "frames or MP4 for higher rates",
        path, fps));
  }
  // giflib's EGifOpenFileName creates files readable by the owner only; open it ourselves.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0)
    throw std::runtime_error(fmt::format("{}: cannot create GIF: {}", path, std::strerror(errno)));
  int err = 0;
  GifFileType* g = EGifOpenFileHandle(fd, &err);
  if (!g) {
    ::close(fd);
    throw std::runtime_error(fmt::format("{}: cannot create GIF: {}", path, gif_error(err)));
  }
  gif_ = g;
}

GifWriter::~GifWriter() {
  try {
    close();
  } catch (...) {
  }
}

void GifWriter::add_frame(const Image& img) {
  auto* g = static_cast<GifFileType*>(gif_);
  if (!g) throw std::runtime_error(fmt::format("{}: GIF already closed", path_));
  if (img.width != width_ || img.height != height_) {
    throw std::invalid_argument(fmt::format("{}: frame is {}x{}, the GIF is {}x{}", path_,
                                            img.width, img.height, width_, height_));
  }
  if (!palette_) {
    palette_ = std::make_unique<GifPalette>(img);
    std::vector<GifColorType> colors(256);
    for (int i = 0; i < 256; ++i) {
      colors[size_t(i)].Red = palette_->colors()[3 * size_t(i)];
      colors[size_t(i)].Green = palette_->colors()[3 * size_t(i) + 1];
      colors[size_t(i)].Blue = palette_->colors()[3 * size_t(i) + 2];
    }
    ColorMapObject* cmap = GifMakeMapObject(256, colors.data());
    EGifSetGifVersion(g, true);
    const int rc = EGifPutScreenDesc(g, width_, height_, 8, 0, cmap);
    GifFreeMapObject(cmap);
    if (rc != GIF_OK) throw std::runtime_error(fmt::format("{}: {}", path_, gif_error(g->Error)));
    // NETSCAPE2.0 application extension: loop forever.
    const unsigned char loop[3] = {1, 0, 0};
    if (EGifPutExtensionLeader(g, APPLICATION_EXT_FUNC_CODE) != GIF_OK ||
        EGifPutExtensionBlock(g, 11, "NETSCAPE2.0") != GIF_OK ||
        EGifPutExtensionBlock(g, 3, loop) != GIF_OK || EGifPutExtensionTrailer(g) != GIF_OK) {
      throw std::runtime_error(fmt::format("{}: {}", path_, gif_error(g->Error)));
    }
  }
  time_cs_ += 100.0 / fps_;
  const long end = std::lround(time_cs_);
  const int delay = int(std::max(1L, end - written_cs_));
  written_cs_ += delay;
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = DISPOSE_DO_NOT;
  gcb.DelayTime = delay;
  gcb.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType ext[4];
  EGifGCBToExtension(&gcb, ext);
  std::vector<uint8_t> idx = palette_->quantize(img);
  if (EGifPutExtension(g, GRAPHICS_EXT_FUNC_CODE, 4, ext) != GIF_OK ||
      EGifPutImageDesc(g, 0, 0, width_, height_, false, nullptr) != GIF_OK) {
    throw std::runtime_error(fmt::format("{}: {}", path_, gif_error(g->Error)));
  }
  for (int y = 0; y < height_; ++y) {
    if (EGifPutLine(g, &idx[size_t(y) * size_t(width_)], width_) != GIF_OK)
      throw std::runtime_error(fmt::format("{}: {}", path_, gif_error(g->Error)));
  }
  ++frames_;
}

void GifWriter::close() {
  auto* g = static_cast<GifFileType*>(gif_);
  if (!g) return;
  gif_ = nullptr;
  int err = 0;
  if (!palette_) {
    // No frame: still a valid (empty) GIF.
    EGifPutScreenDesc(g, width_, height_, 8, 0, nullptr);
  }
  if (EGifCloseFile(g, &err) != GIF_OK)
    throw std::runtime_error(fmt::format("{}: closing GIF: {}", path_, gif_error(err)));
}

std::vector<Image> read_gif(const std::string& path, int* delay_cs_sum) {
  int err = 0;
  GifFileType* g = DGifOpenFileName(path.c_str(), &err);
  if (!g) throw std::runtime_error(fmt::format("{}: cannot open GIF: {}", path, gif_error(err)));
  if (DGifSlurp(g) != GIF_OK) {
    const std::string msg = gif_error(g->Error);
    DGifCloseFile(g, &err);
    throw std::runtime_error(fmt::format("{}: damaged GIF: {}", path, msg));
  }
  std::vector<Image> frames;
  Image canvas(g->SWidth, g->SHeight);
  int sum = 0;
  for (int i = 0; i < g->ImageCount; ++i) {
    const SavedImage& si = g->SavedImages[i];
    const ColorMapObject* cmap = si.ImageDesc.ColorMap ? si.ImageDesc.ColorMap : g->SColorMap;
    if (!cmap) {
      DGifCloseFile(g, &err);
      throw std::runtime_error(fmt::format("{}: frame {} has no colour map", path, i));
    }
    GraphicsControlBlock gcb{};
    if (DGifSavedExtensionToGCB(g, i, &gcb) == GIF_OK) sum += gcb.DelayTime;
    const GifImageDesc& d = si.ImageDesc;
    for (int y = 0; y < d.Height; ++y) {
      for (int x = 0; x < d.Width; ++x) {
        const int c = si.RasterBits[size_t(y) * size_t(d.Width) + size_t(x)];
        if (c >= cmap->ColorCount || x + d.Left >= canvas.width || y + d.Top >= canvas.height)
          continue;
        uint8_t* p = canvas.at(x + d.Left, y + d.Top);
        p[0] = cmap->Colors[c].Red, p[1] = cmap->Colors[c].Green, p[2] = cmap->Colors[c].Blue;
      }
    }
    frames.push_back(canvas);
  }
  DGifCloseFile(g, &err);
  if (delay_cs_sum) *delay_cs_sum = sum;
  return frames;
}

void write_png(const std::string& path, const Image& img) {
  png_image pi;
  std::memset(&pi, 0, sizeof(pi));
  pi.version = PNG_IMAGE_VERSION;
  pi.width = png_uint_32(img.width);
  pi.height = png_uint_32(img.height);
  pi.format = PNG_FORMAT_RGB;
  if (!png_image_write_to_file(&pi, path.c_str(), 0, img.rgb.data(), img.width * 3, nullptr)) {
    throw std::runtime_error(fmt::format("{}: cannot write PNG: {}", path, pi.message));
  }
}

Image read_png(const std::string& path) {
  png_image pi;
  std::memset(&pi, 0, sizeof(pi));
  pi.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&pi, path.c_str()))
    throw std::runtime_error(fmt::format("{}: cannot read PNG: {}", path, pi.message));
  pi.format = PNG_FORMAT_RGB;
  Image img(int(pi.width), int(pi.height));
  if (!png_image_finish_read(&pi, nullptr, img.rgb.data(), int(pi.width) * 3, nullptr)) {
    png_image_free(&pi);
    throw std::runtime_error(fmt::format("{}: damaged PNG: {}", path, pi.message));
  }
  return img;
}

bool ffmpeg_available() {
  return std::system("command -v ffmpeg >/dev/null 2>&1") == 0;
}

Mp4Writer::Mp4Writer(const std::string& path, int width, int height, double fps) : path_(path) {
  if (!ffmpeg_available()) {
    throw std::runtime_error(fmt::format(
        "{}: MP4 output needs ffmpeg, which is not installed (apt-get install ffmpeg), or write "
        "a .gif or a folder of PNG frames instead",
        path));
  }
  // Single quotes keep the path literal; a quote inside it is escaped the shell's way.
  std::string quoted = "'";
  for (char c : path) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  const std::string cmd = fmt::format(
      "ffmpeg -loglevel error -y -f rawvideo -pix_fmt rgb24 -s {}x{} -r {} -i - -c:v libx264 "
      "-pix_fmt yuv420p -movflags +faststart {}",
      width, height, fps, quoted);
  pipe_ = popen(cmd.c_str(), "w");
  if (!pipe_) throw std::runtime_error(fmt::format("{}: cannot start ffmpeg", path));
}

Mp4Writer::~Mp4Writer() {
  try {
    close();
  } catch (...) {
  }
}

void Mp4Writer::add_frame(const Image& img) {
  if (!pipe_ || std::fwrite(img.rgb.data(), 1, img.rgb.size(), pipe_) != img.rgb.size())
    throw std::runtime_error(fmt::format("{}: ffmpeg stopped taking frames", path_));
}

void Mp4Writer::close() {
  if (!pipe_) return;
  const int rc = pclose(pipe_);
  pipe_ = nullptr;
  if (rc != 0)
    throw std::runtime_error(fmt::format("{}: ffmpeg failed (exit status {})", path_, rc));
}

}  // namespace foos
