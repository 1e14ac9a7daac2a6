// Terrell service: bearer tokens (RFC 6750) from a file an operator writes: one per line, the
// token itself or "sha256:" + the hex SHA-256 of it (so the file need not hold secrets). Blank
// lines and lines starting with '#' are skipped. Only digests are kept; a presented token is
// hashed and compared with every digest in constant time (no early exit, CRYPTO_memcmp), so
// neither the timing nor the order of the file says how much of a guess was right. Each token
// has a principal, "token:" + the first 16 hex digits of its digest: the same for a token and
// its hash, stable across reloads, and safe to log (it does not reveal the token).
// Thread-safe: reload() swaps the whole set at once.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "renderer/core/result.h"

namespace terrell::service {

using TokenDigest = std::array<std::uint8_t, 32>;

TokenDigest sha256_of(std::string_view text);
// "token:" + the first 16 hex digits of the digest.
std::string principal_of(const TokenDigest& digest);

// The digests a tokens file lists; errors name the line (never its text: it may be a secret).
// A token is at least 16 characters of RFC 6750's b64token alphabet; a file with no token is
// an error (it would lock every client out).
Result<std::vector<TokenDigest>> parse_tokens(const std::string& text);

// The token of an Authorization header value: "Bearer <token>" (scheme in any case, one or
// more spaces), else nullopt.
std::optional<std::string_view> bearer_token(std::string_view authorization);

class BearerTokens {
 public:
  // Reads the file; an unreadable file or one without tokens is an error.
  static Result<std::unique_ptr<BearerTokens>> load(const std::filesystem::path& file);
  explicit BearerTokens(std::vector<TokenDigest> digests, std::filesystem::path file = {});

  // Reads the file again. On an error the tokens in use stay as they were.
  Status reload();
  // The principal of a known token, else nullopt. The time taken depends on the number of
  // tokens only.
  std::optional<std::string> principal(std::string_view token) const;
  std::size_t size() const;
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  mutable std::mutex mutex_;
  std::shared_ptr<const std::vector<TokenDigest>> digests_;
};

}  // namespace terrell::service
