// Terrell test support: HTTP client and server process (see http_client.h).
#include "tests/support/http_client.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace terrell::testing {

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

using Clock = std::chrono::steady_clock;

}  // namespace

// A raw loopback connection, for clients that misbehave.
// `from`: the source address (another loopback address stands for another client).
int connect_raw(int port, const char* from) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (from != nullptr) {
    sockaddr_in src{};
    src.sin_family = AF_INET;
    ::inet_pton(AF_INET, from, &src.sin_addr);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&src), sizeof src) != 0) {
      ::close(fd);
      return -1;
    }
  }
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// A raw HTTP/1.1 response as HttpResult (status 0 if it is not one).
HttpResult parse_response(const std::string& raw) {
  HttpResult r;
  const auto end = raw.find("\r\n\r\n");
  if (raw.rfind("HTTP/1.", 0) != 0 || end == std::string::npos) return r;
  r.status = std::atoi(raw.c_str() + 9);
  for (std::size_t pos = raw.find("\r\n") + 2; pos < end;) {
    const std::size_t eol = raw.find("\r\n", pos);
    const std::string line = raw.substr(pos, eol - pos);
    const auto colon = line.find(':');
    if (colon != std::string::npos) {
      std::string name = line.substr(0, colon);
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      r.headers[name] = line.substr(line.find_first_not_of(' ', colon + 1));
    }
    pos = eol + 2;
  }
  r.body = raw.substr(end + 4);
  return r;
}

RawConnection::~RawConnection() {
  if (fd_ >= 0) ::close(fd_);
}

bool RawConnection::send(const std::string& bytes) {
  return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
         static_cast<ssize_t>(bytes.size());
}

HttpResult RawConnection::next(int timeout_ms, bool head) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    const auto end = buf_.find("\r\n\r\n");
    if (end != std::string::npos) {
      HttpResult r = parse_response(buf_.substr(0, end + 4));
      const std::size_t length =
          head ? 0 : static_cast<std::size_t>(std::atoll(r.header("content-length").c_str()));
      if (buf_.size() >= end + 4 + length) {
        r.body = buf_.substr(end + 4, length);
        buf_.erase(0, end + 4 + length);
        return r;
      }
    }
    if (!fill(deadline)) return {};
  }
}

bool RawConnection::closed_within(int timeout_ms) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  while (Clock::now() < deadline) {
    if (!fill(deadline)) return eof_;
  }
  return eof_;
}

bool RawConnection::fill(Clock::time_point deadline) {
  while (Clock::now() < deadline) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    char chunk[8192];
    const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
    if (n <= 0) {
      eof_ = true;
      return false;
    }
    buf_.append(chunk, static_cast<std::size_t>(n));
    return true;
  }
  return false;
}

HttpResult http_request(int port, const std::string& method, const std::string& path,
                        const std::string& body, const std::map<std::string, std::string>& headers,
                        int timeout_ms) {
  HttpResult result;
  const int fd = connect_raw(port);
  if (fd < 0) return result;
  std::string req = method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n";
  bool has_length = false;
  for (const auto& [k, v] : headers) {
    req += k + ": " + v + "\r\n";
    has_length = has_length || lower(k) == "content-length" || lower(k) == "transfer-encoding";
  }
  if (!has_length && (!body.empty() || method == "POST" || method == "PUT")) {
    req += "Content-Length: " + std::to_string(body.size()) + "\r\n";
  }
  req += "\r\n";
  req += body;
  std::size_t sent = 0;
  while (sent < req.size()) {
    const ssize_t n = ::send(fd, req.data() + sent, req.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;  // the server may answer early (413) and close: read what it said
    sent += static_cast<std::size_t>(n);
  }
  std::string raw;
  char buf[65536];
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) break;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    raw.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  const auto end = raw.find("\r\n\r\n");
  if (raw.rfind("HTTP/1.", 0) != 0 || end == std::string::npos) return result;
  result.status = std::atoi(raw.c_str() + 9);
  std::size_t pos = raw.find("\r\n") + 2;
  while (pos < end) {
    const std::size_t eol = raw.find("\r\n", pos);
    const std::string line = raw.substr(pos, eol - pos);
    const auto colon = line.find(':');
    if (colon != std::string::npos) {
      std::string v = line.substr(colon + 1);
      v.erase(0, v.find_first_not_of(' '));
      result.headers[lower(line.substr(0, colon))] = v;
    }
    pos = eol + 2;
  }
  result.body = raw.substr(end + 4);
  return result;
}

std::string multipart_body(const std::vector<FormPart>& parts, std::string* content_type) {
  const std::string boundary = "terrell-test-boundary-7d1f3a";
  std::string out;
  for (const FormPart& p : parts) {
    out += "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + p.name + "\"";
    if (!p.filename.empty()) out += "; filename=\"" + p.filename + "\"";
    out += "\r\n";
    if (!p.content_type.empty()) out += "Content-Type: " + p.content_type + "\r\n";
    out += "\r\n" + p.bytes + "\r\n";
  }
  out += "--" + boundary + "--\r\n";
  *content_type = "multipart/form-data; boundary=" + boundary;
  return out;
}

ServerProcess::ServerProcess(const std::string& binary, const std::vector<std::string>& args,
                             int ready_timeout_ms, bool require_ready) {
  int out[2];
  if (::pipe(out) != 0) return;
  pid_ = ::fork();
  if (pid_ == 0) {
    ::dup2(out[1], 1);
    ::dup2(out[1], 2);
    ::close(out[0]);
    ::close(out[1]);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(binary.c_str()));
    static char serve[] = "serve";
    argv.push_back(serve);
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(out[1]);
  out_fd_ = out[0];
  ::fcntl(out_fd_, F_SETFL, O_NONBLOCK);
  reader_ = std::thread([this] { read_output(); });
  const auto deadline = Clock::now() + std::chrono::milliseconds(ready_timeout_ms);
  int port = 0;
  while (Clock::now() < deadline && port == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const std::string text = log();
    const auto at = text.find("listening on ");
    if (at != std::string::npos) {
      const auto colon = text.find(':', at + 13);
      if (colon != std::string::npos) port = std::atoi(text.c_str() + colon + 1);
    }
    int status = 0;
    if (port == 0 && ::waitpid(pid_, &status, WNOHANG) == pid_) {  // it exited
      pid_ = -1;
      break;
    }
  }
  if (port == 0) return;
  if (!require_ready) {
    port_ = port;
    return;
  }
  while (Clock::now() < deadline) {
    if (http_request(port, "GET", "/readyz", {}, {}, 2000).status == 200) {
      port_ = port;
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0) terminate();
  stop_reading();
  if (out_fd_ >= 0) ::close(out_fd_);
}

std::string ServerProcess::log() const {
  std::lock_guard<std::mutex> lock(log_mutex_);
  return log_;
}

void ServerProcess::read_output() {
  char buf[4096];
  while (!stop_.load()) {
    pollfd p{out_fd_, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    const ssize_t n = ::read(out_fd_, buf, sizeof buf);
    if (n == 0) return;  // every writer closed it: the server (and its children) ended
    if (n > 0) {
      std::lock_guard<std::mutex> lock(log_mutex_);
      log_.append(buf, static_cast<std::size_t>(n));
    }
  }
}

void ServerProcess::stop_reading() {
  stop_ = true;
  if (reader_.joinable()) reader_.join();
  // What is still in the pipe (the last lines before an exit).
  char buf[4096];
  ssize_t n = 0;
  while (out_fd_ >= 0 && (n = ::read(out_fd_, buf, sizeof buf)) > 0) {
    std::lock_guard<std::mutex> lock(log_mutex_);
    log_.append(buf, static_cast<std::size_t>(n));
  }
}

int ServerProcess::terminate(int timeout_ms) {
  if (pid_ <= 0) return -1;
  ::kill(pid_, SIGTERM);
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  int status = 0;
  while (Clock::now() < deadline) {
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      pid_ = -1;
      // What it wrote last (an abort's message, say) and how it ended, for the failure's log.
      stop_reading();
      if (WIFSIGNALED(status)) {
        std::lock_guard<std::mutex> lock(log_mutex_);
        log_ += "[test] the server was ended by signal " + std::to_string(WTERMSIG(status)) + " (" +
                ::strsignal(WTERMSIG(status)) + ")\n";
      }
      return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill_now();
  return -1;
}

void ServerProcess::kill_now() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

}  // namespace terrell::testing
