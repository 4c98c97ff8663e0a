#include "io/seal.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "io/outputs.hpp"

namespace quadtrack {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kDigits = 16;
/// A seal is looked for in the whole file (a video's comment may be at its end) up to this size [B].
constexpr std::size_t kMaxSealedBytes = std::size_t{4} << 30;

bool is_hex(char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); }

/// Offset of the 16 digits of the first seal token, or npos.
std::size_t digits_at(const std::string& bytes) {
  const std::size_t at = bytes.find(kSealTag);
  if (at == std::string::npos) return std::string::npos;
  const std::size_t d = at + std::strlen(kSealTag);
  if (d + kDigits > bytes.size()) return std::string::npos;
  for (std::size_t i = 0; i < kDigits; ++i)
    if (!is_hex(bytes[d + i])) return std::string::npos;
  return d;
}

std::uint32_t be32(const std::string& b, std::size_t at) {
  return (std::uint32_t(static_cast<unsigned char>(b[at])) << 24) | (std::uint32_t(static_cast<unsigned char>(b[at + 1])) << 16) |
         (std::uint32_t(static_cast<unsigned char>(b[at + 2])) << 8) | std::uint32_t(static_cast<unsigned char>(b[at + 3]));
}

/// In a PNG, the offset of the CRC of the chunk whose data holds byte `at`, or npos (not a PNG, or not in a chunk).
std::size_t png_crc_at(const std::string& b, std::size_t at) {
  static const std::string sig("\x89PNG\r\n\x1a\n", 8);
  if (b.compare(0, 8, sig) != 0) return std::string::npos;
  for (std::size_t c = 8; c + 12 <= b.size();) {
    const std::size_t len = be32(b, c), data = c + 8, crc = data + len;
    if (crc + 4 > b.size()) return std::string::npos;
    if (at >= data && at < crc) return crc;
    c = crc + 4;
  }
  return std::string::npos;
}

std::uint32_t crc32(const char* p, std::size_t n) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;  // PNG's CRC-32 (ISO 3309)
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = table[(c ^ static_cast<unsigned char>(p[i])) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

/// The hash a seal at `digits` must carry: the bytes with the digits as '0' and a PNG chunk's CRC as zeros.
std::string masked_hash(std::string b, std::size_t digits) {
  std::memset(b.data() + digits, '0', kDigits);
  if (const std::size_t crc = png_crc_at(b, digits); crc != std::string::npos) std::memset(b.data() + crc, 0, 4);
  return fnv1a64_hex(b);
}

/// The file's bytes (never through a link: a link at the path is not ours), or nullopt if it is not a
/// regular file or cannot be read (read_file's size cap, kMaxSealedBytes, applies).
std::optional<std::string> read_regular(const fs::path& file) {
  struct stat st {};
  if (::lstat(file.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return std::nullopt;
  try {
    return read_file(file, kMaxSealedBytes);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

/// Files up to this size are read whole; a larger one (a video) is read twice in blocks, in constant
/// memory: once for its seal token, once for its hash. [B]
constexpr std::size_t kWholeBytes = std::size_t{16} << 20;

/// What a streamed read of a large regular file found: whether it is one, the offset of the seal's
/// digits (npos: none), whether they match, and whether it mentions the mark at all.
struct Streamed {
  bool regular = false, large = false, matches = false, mark = false;
  std::size_t digits = std::string::npos;
};

Streamed stream_seal(const fs::path& file) {
  Streamed r;
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) return r;
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return r;
  }
  r.regular = true;
  r.large = static_cast<std::uint64_t>(st.st_size) > kWholeBytes;
  if (!r.large) {
    ::close(fd);
    return r;
  }
  const std::string tag = kSealTag;
  const std::size_t keep = tag.size() + kDigits;  // a token split across two blocks is still found
  std::vector<char> buf(1 << 20);
  std::string window;
  std::size_t base = 0;  // file offset of window[0]
  for (ssize_t n; r.digits == std::string::npos && (n = ::read(fd, buf.data(), buf.size())) > 0;) {
    window.append(buf.data(), static_cast<std::size_t>(n));
    r.mark = r.mark || window.find(kProvenance) != std::string::npos;
    for (std::size_t at = window.find(tag); at != std::string::npos; at = window.find(tag, at + 1)) {
      if (at + keep > window.size()) break;  // its digits are in the next block
      bool hex = true;
      for (std::size_t i = 0; i < kDigits; ++i) hex = hex && is_hex(window[at + tag.size() + i]);
      if (hex) {
        r.digits = base + at + tag.size();
        break;
      }
    }
    if (r.digits == std::string::npos && window.size() > keep) {
      base += window.size() - keep;
      window.erase(0, window.size() - keep);
    }
  }
  if (r.digits != std::string::npos) {
    // The hash of the file with the digits read as '0', and the digits as written.
    std::uint64_t h = 14695981039346656037ull;
    std::string written;
    std::size_t off = 0;
    ::lseek(fd, 0, SEEK_SET);
    for (ssize_t n; (n = ::read(fd, buf.data(), buf.size())) > 0; off += static_cast<std::size_t>(n))
      for (ssize_t i = 0; i < n; ++i) {
        const std::size_t at = off + static_cast<std::size_t>(i);
        const bool digit = at >= r.digits && at < r.digits + kDigits;
        if (digit) written += buf[static_cast<std::size_t>(i)];
        h ^= static_cast<unsigned char>(digit ? '0' : buf[static_cast<std::size_t>(i)]);
        h *= 1099511628211ull;
      }
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
    r.matches = written == hex;
  }
  ::close(fd);
  return r;
}

}  // namespace

std::optional<std::string> seal_bytes(std::string b) {
  const std::size_t at = b.find(kSealPlaceholder);
  if (at == std::string::npos || digits_at(b) != at + std::strlen(kSealTag)) return std::nullopt;  // not the first token
  const std::size_t digits = at + std::strlen(kSealTag);
  const std::string h = masked_hash(b, digits);
  std::memcpy(b.data() + digits, h.data(), kDigits);
  if (const std::size_t crc = png_crc_at(b, digits); crc != std::string::npos) {
    // The chunk starts 8 bytes before its data; its CRC covers the type and the data.
    std::size_t c = 8;
    while (c + 8 + be32(b, c) != crc) c += 12 + be32(b, c);
    const std::uint32_t v = crc32(b.data() + c + 4, 4 + be32(b, c));
    for (int i = 0; i < 4; ++i) b[crc + static_cast<std::size_t>(i)] = static_cast<char>((v >> (24 - 8 * i)) & 0xFF);
  }
  return b;
}

bool sealed_bytes(const std::string& b) {
  const std::size_t digits = digits_at(b);
  if (digits == std::string::npos) return false;
  return b.compare(digits, kDigits, masked_hash(b, digits)) == 0;
}

bool has_mark(const std::string& b) {
  return b.find(kSealTag) != std::string::npos || b.find(kProvenance) != std::string::npos ||
         b.find("Software\0quadtrack", 0, 18) != std::string::npos;
}

bool sealed(const fs::path& file) {
  // A large file is a video or not ours (a PNG figure is far below kWholeBytes, so its CRC rule is not needed).
  if (const Streamed s = stream_seal(file); !s.regular || s.large) return s.regular && s.matches;
  const std::optional<std::string> b = read_regular(file);
  return b && sealed_bytes(*b);
}

bool seal_file(const fs::path& file) {
  const std::optional<std::string> b = read_regular(file);
  if (!b) throw std::runtime_error(file.string() + ": cannot be read as a regular file to seal it");
  std::optional<std::string> s = seal_bytes(*b);
  if (!s) return false;
  // In place, at the digits (and a PNG's CRC): the rest of the file is unchanged.
  const int fd = ::open(file.c_str(), O_WRONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) throw std::runtime_error(file.string() + ": cannot be opened to seal it: " + std::strerror(errno));
  std::size_t done = 0;
  while (done < s->size()) {
    const ssize_t n = ::pwrite(fd, s->data() + done, s->size() - done, static_cast<off_t>(done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = errno;
      ::close(fd);
      throw WriteError(file.string() + ": cannot be sealed: " + std::strerror(e));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) throw WriteError(file.string() + ": cannot be sealed: " + std::strerror(errno));
  return true;
}

std::string unsealed_reason(const fs::path& file) {
  if (const Streamed s = stream_seal(file); s.regular && s.large) {
    if (s.digits != std::string::npos) return "its quadtrack seal does not match its bytes: it was edited since quadtrack wrote it";
    return s.mark ? std::string("it mentions \"") + kProvenance + "\" but carries no seal of its content"
                  : std::string("it carries no quadtrack seal (\"") + kSealTag + "...\")";
  }
  const std::optional<std::string> b = read_regular(file);
  if (!b) return "it cannot be read as a regular file";
  if (digits_at(*b) != std::string::npos)
    return "its quadtrack seal does not match its bytes: it was edited since quadtrack wrote it";
  if (has_mark(*b))
    return std::string("it mentions \"") + kProvenance + "\" but carries no seal of its content (a person's text that quotes the "
           "mark, or a file an older quadtrack wrote), so it cannot be told apart from a file of yours";
  return std::string("it carries no quadtrack seal (\"") + kSealTag + "...\")";
}

}  // namespace quadtrack
