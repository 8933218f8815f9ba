#include "rl/files/file_io.h"

#include <fcntl.h>
#include <flatbuffers/base.h>
#include <fmt/format.h>
#include <openssl/evp.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>

namespace foos {

namespace fs = std::filesystem;

namespace {
// The FlatBuffers verifier asserts (in debug builds) that a buffer is below this size; no
// file foos writes is larger.
constexpr size_t kMaxFileSize = FLATBUFFERS_MAX_BUFFER_SIZE - 1;

fs::path folder_of(const std::string& path) {
  fs::path dir = fs::path(path).parent_path();
  return dir.empty() ? fs::path(".") : dir;
}
}  // namespace

Sha256::Sha256() : ctx_(EVP_MD_CTX_new()) {
  if (!ctx_ || EVP_DigestInit_ex(ctx_, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(ctx_);
    throw FileError("SHA-256: OpenSSL EVP_DigestInit_ex failed");
  }
}

Sha256::~Sha256() {
  EVP_MD_CTX_free(ctx_);
}

void Sha256::update(const void* data, size_t size) {
  if (size && EVP_DigestUpdate(ctx_, data, size) != 1)
    throw FileError("SHA-256: OpenSSL EVP_DigestUpdate failed");
}

std::array<uint8_t, 32> Sha256::final() {
  std::array<uint8_t, 32> md{};
  unsigned len = 0;
  if (EVP_DigestFinal_ex(ctx_, md.data(), &len) != 1 || len != md.size())
    throw FileError("SHA-256: OpenSSL EVP_DigestFinal_ex failed");
  return md;
}

std::string hex_string(const uint8_t* p, size_t n) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s(2 * n, '0');
  for (size_t i = 0; i < n; ++i) {
    s[2 * i] = kDigits[p[i] >> 4];
    s[2 * i + 1] = kDigits[p[i] & 15];
  }
  return s;
}

void write_file_atomic(const std::string& path, const void* data, size_t size) {
  const fs::path dir = folder_of(path);
  // mkstemp gives a unique name even when a killed writer with a recycled pid left one.
  std::string tmpl = path + ".tmp.XXXXXX";
  int fd = ::mkostemp(tmpl.data(), O_CLOEXEC);
  if (fd < 0)
    throw FileError(fmt::format(
        "{}: cannot create a temporary file in {}: {}; check that the folder exists and is "
        "writable",
        path, dir.string(), std::strerror(errno)));
  const std::string tmp = tmpl;
  auto fail_io = [&](const char* step) {
    int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    throw FileError(fmt::format("{}: {} {} failed: {}; check free space and permissions", path,
                                step, tmp, std::strerror(err)));
  };
  if (::fchmod(fd, 0644) != 0) fail_io("fchmod");  // mkstemp creates 0600
  const auto* p = static_cast<const uint8_t*>(data);
  size_t left = size;
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_io("write to");
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) fail_io("fsync of");
  if (::close(fd) != 0) {
    int err = errno;
    ::unlink(tmp.c_str());
    throw FileError(fmt::format("{}: closing {} failed: {}", path, tmp, std::strerror(err)));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    int err = errno;
    ::unlink(tmp.c_str());
    throw FileError(fmt::format("{}: renaming {} over it failed: {}; check permissions", path, tmp,
                                std::strerror(err)));
  }
  // Make the rename durable. Some filesystems cannot fsync a folder (EINVAL): the rename is
  // still atomic there, only not yet on disk.
  int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0)
    throw FileError(fmt::format("{}: cannot open folder {} to fsync it: {}", path, dir.string(),
                                std::strerror(errno)));
  if (::fsync(dfd) != 0 && errno != EINVAL) {
    int err = errno;
    ::close(dfd);
    throw FileError(
        fmt::format("{}: fsync of folder {} failed: {}", path, dir.string(), std::strerror(err)));
  }
  ::close(dfd);
}

std::vector<uint8_t> read_file_bytes(const std::string& path) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    throw FileError(fmt::format("{}: cannot open: {}; check the path", path, std::strerror(errno)));
  std::unique_ptr<int, void (*)(int*)> guard(&fd, [](int* f) { ::close(*f); });
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    throw FileError(fmt::format("{}: cannot stat: {}", path, std::strerror(errno)));
  if (S_ISDIR(st.st_mode))
    throw FileError(fmt::format(
        "{}: is a folder, not a file; pass a file (a checkpoint: e.g. {}/best.ckpt)", path, path));
  if (!S_ISREG(st.st_mode))
    throw FileError(fmt::format("{}: is not a regular file; pass a foos file", path));
  if (static_cast<uint64_t>(st.st_size) > kMaxFileSize)
    throw FileError(fmt::format(
        "{}: the file is {} bytes long, larger than any file foos writes can be (2 GiB); "
        "pass a foos file",
        path, st.st_size));
  std::vector<uint8_t> bytes(static_cast<size_t>(st.st_size));
  size_t got = 0;
  while (got < bytes.size()) {
    ssize_t n = ::read(fd, bytes.data() + got, bytes.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw FileError(fmt::format("{}: read failed: {}", path, std::strerror(errno)));
    }
    if (n == 0) break;  // shrank while reading: parse what is there (it will fail verification)
    got += static_cast<size_t>(n);
  }
  bytes.resize(got);
  return bytes;
}

std::vector<uint8_t> sha256(const void* data, size_t size) {
  Sha256 d;
  d.update(data, size);
  auto md = d.final();
  return {md.begin(), md.end()};
}

std::string sha256_hex(const void* data, size_t size) {
  auto md = sha256(data, size);
  return hex_string(md.data(), md.size());
}

std::string sha256_file_hex(const std::string& path) {
  auto bytes = read_file_bytes(path);
  return sha256_hex(bytes.data(), bytes.size());
}

}  // namespace foos
