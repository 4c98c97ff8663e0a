#pragma once
// A file's seal: quadtrack's mark bound to the file's own bytes, so that ownership is decided by content,
// never by a phrase. A file quadtrack writes outside a result directory (a page, a figure, a video, a
// designed scenario) carries, in its mark, the token
//
//     qt-seal:HHHHHHHHHHHHHHHH
//
// where H is the FNV-1a 64 hash (hex) of the whole file with those 16 digits read as '0' (and, in a PNG,
// the CRC of the chunk holding them read as four zero bytes: it covers the digits). A writer puts
// kSealPlaceholder in its mark, then seal_bytes() fills it in. A file is quadtrack's (sealed() is true)
// only if its first seal token matches its bytes: a user's file that quotes the mark, or a quadtrack file
// edited since, carries no valid seal. This tells accidents apart, not forgery (FNV is not a security hash).
//
// The rule has this one implementation; the Python tools reach it through `quadtrack files`.
#include <filesystem>
#include <optional>
#include <string>

namespace quadtrack {

inline constexpr const char* kSealTag = "qt-seal:";
inline constexpr const char* kSealPlaceholder = "qt-seal:0000000000000000";

/// `bytes` with its first kSealPlaceholder filled in (and a PNG chunk's CRC fixed); nullopt if it has none.
std::optional<std::string> seal_bytes(std::string bytes);

/// Whether `bytes` carries a seal (its first qt-seal token) that matches them.
bool sealed_bytes(const std::string& bytes);

/// Whether `bytes` has a seal token at all (valid or not) or quadtrack's older mark without one.
bool has_mark(const std::string& bytes);

/// The regular file at `file` (never through a link) is sealed and its seal matches.
bool sealed(const std::filesystem::path& file);

/// Seals the file at `file` in place (it must carry kSealPlaceholder): false if it has none.
/// Throws std::runtime_error naming the file when it cannot be read or written.
bool seal_file(const std::filesystem::path& file);

/// Why an existing regular file that is not sealed is not quadtrack's, in words for a refusal: it carries
/// no mark, an older quadtrack's mark without a seal, or a seal its bytes no longer match (edited).
std::string unsealed_reason(const std::filesystem::path& file);

}  // namespace quadtrack
