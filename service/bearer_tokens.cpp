// Terrell service: bearer tokens (see bearer_tokens.h).
#include "service/bearer_tokens.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <cctype>

#include "service/file_io.h"
#include "service/hex.h"

namespace terrell::service {

namespace {

// A tokens file is a few lines; anything larger is not one.
constexpr std::uint64_t kMaxTokensFileBytes = 1u << 20;
constexpr std::size_t kMinTokenLength = 16;

bool b64token_char(unsigned char c) {
  return std::isalnum(c) != 0 || c == '-' || c == '.' || c == '_' || c == '~' || c == '+' ||
         c == '/';
}

// RFC 6750: b64token = 1*( ALPHA / DIGIT / "-" / "." / "_" / "~" / "+" / "/" ) *"="
bool is_b64token(std::string_view t) {
  std::size_t i = 0;
  while (i < t.size() && b64token_char(static_cast<unsigned char>(t[i]))) ++i;
  if (i == 0) return false;
  while (i < t.size() && t[i] == '=') ++i;
  return i == t.size();
}

std::optional<TokenDigest> parse_hex_digest(std::string_view hex) {
  if (hex.size() != 64) return std::nullopt;
  TokenDigest d{};
  for (std::size_t i = 0; i < 32; ++i) {
    unsigned v = 0;
    for (int k = 0; k < 2; ++k) {
      const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(hex[2 * i + k])));
      const int nibble = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
      if (nibble < 0) return std::nullopt;
      v = v * 16 + static_cast<unsigned>(nibble);
    }
    d[i] = static_cast<std::uint8_t>(v);
  }
  return d;
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())) != 0) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())) != 0) s.remove_suffix(1);
  return s;
}

}  // namespace

TokenDigest sha256_of(std::string_view text) {
  TokenDigest d{};
  unsigned int len = 0;
  EVP_Digest(text.data(), text.size(), d.data(), &len, EVP_sha256(), nullptr);
  return d;
}

std::string principal_of(const TokenDigest& digest) { return "token:" + to_hex(digest.data(), 8); }

Result<std::vector<TokenDigest>> parse_tokens(const std::string& text) {
  std::vector<TokenDigest> out;
  std::size_t line_no = 0;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    ++line_no;
    const std::string_view line = trimmed(std::string_view(text).substr(start, end - start));
    start = end + 1;
    if (line.empty() || line.front() == '#') continue;
    const std::string where = "tokens file line " + std::to_string(line_no);
    if (line.rfind("sha256:", 0) == 0) {
      auto d = parse_hex_digest(line.substr(7));
      if (!d) {
        return make_error(ErrorCode::invalid_argument,
                          where + ": sha256: must be followed by 64 hex digits");
      }
      out.push_back(*d);
      continue;
    }
    if (!is_b64token(line)) {
      return make_error(ErrorCode::invalid_argument,
                        where +
                            ": a token is letters, digits and - . _ ~ + / (then '=' "
                            "padding), or sha256:<hex>");
    }
    if (line.size() < kMinTokenLength) {
      return make_error(
          ErrorCode::invalid_argument,
          where + ": a token must be at least " + std::to_string(kMinTokenLength) + " characters");
    }
    out.push_back(sha256_of(line));
  }
  if (out.empty()) {
    return make_error(ErrorCode::invalid_argument,
                      "the tokens file lists no token (every client would be refused)");
  }
  return out;
}

std::optional<std::string_view> bearer_token(std::string_view authorization) {
  constexpr std::string_view kScheme = "bearer";
  if (authorization.size() <= kScheme.size()) return std::nullopt;
  for (std::size_t i = 0; i < kScheme.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(authorization[i])) != kScheme[i])
      return std::nullopt;
  }
  std::string_view rest = authorization.substr(kScheme.size());
  if (rest.front() != ' ') return std::nullopt;
  while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
  while (!rest.empty() && (rest.back() == ' ' || rest.back() == '\t')) rest.remove_suffix(1);
  if (!is_b64token(rest)) return std::nullopt;
  return rest;
}

Result<std::unique_ptr<BearerTokens>> BearerTokens::load(const std::filesystem::path& file) {
  auto t = std::make_unique<BearerTokens>(std::vector<TokenDigest>{}, file);
  if (auto st = t->reload(); !st) return st.error();
  return t;
}

BearerTokens::BearerTokens(std::vector<TokenDigest> digests, std::filesystem::path file)
    : file_(std::move(file)),
      digests_(std::make_shared<const std::vector<TokenDigest>>(std::move(digests))) {}

Status BearerTokens::reload() {
  auto bytes = read_regular_file(file_, kMaxTokensFileBytes);
  if (!bytes) {
    return make_error(bytes.error().code, "cannot read the tokens file " + file_.string() + ": " +
                                              bytes.error().message);
  }
  auto digests = parse_tokens(std::string(bytes->begin(), bytes->end()));
  if (!digests) {
    return make_error(digests.error().code, file_.string() + ": " + digests.error().message);
  }
  auto next = std::make_shared<const std::vector<TokenDigest>>(std::move(*digests));
  std::lock_guard<std::mutex> lock(mutex_);
  digests_ = std::move(next);
  return {};
}

std::optional<std::string> BearerTokens::principal(std::string_view token) const {
  std::shared_ptr<const std::vector<TokenDigest>> digests;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    digests = digests_;
  }
  const TokenDigest presented = sha256_of(token);
  // Every digest is compared, whatever matched before it.
  std::size_t found = digests->size();
  for (std::size_t i = 0; i < digests->size(); ++i) {
    const bool same = CRYPTO_memcmp(presented.data(), (*digests)[i].data(), presented.size()) == 0;
    found = same ? i : found;
  }
  if (found == digests->size()) return std::nullopt;
  return principal_of((*digests)[found]);
}

std::size_t BearerTokens::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return digests_->size();
}

}  // namespace terrell::service
