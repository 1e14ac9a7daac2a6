// Terrell service: the access log's lines and request ids (service/access_log.h).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "service/access_log.h"

namespace terrell::service {
namespace {

AccessRecord render_record() {
  AccessRecord r;
  r.time = "2026-12-17T20:49:49.126Z";
  r.request_id = "job-42";
  r.client = "127.0.0.1";
  r.method = "POST";
  r.path = "/v1/render";
  r.status = 200;
  r.bytes = 1234;
  r.duration_ms = 41.25;
  r.server_timing = "faces_render;dur=20.000, total;dur=40.000";
  return r;
}

TEST(AccessLog, ATextLineSplitsIntoItsFields) {
  const std::string line = format_access(render_record(), LogFormat::text);
  EXPECT_EQ(line,
            "2026-12-17T20:49:49.126Z job-42 127.0.0.1 POST /v1/render 200 1234 41.2ms "
            "timing=\"faces_render;dur=20.000, total;dur=40.000\"");
  // A path with a space or a quote is quoted, so it cannot forge fields or lines.
  AccessRecord odd = render_record();
  odd.path = "/a b\"\n";
  odd.server_timing.clear();
  odd.batch = "b-01";
  EXPECT_EQ(format_access(odd, LogFormat::text),
            "2026-12-17T20:49:49.126Z job-42 127.0.0.1 POST \"/a b\\\"\\n\" 200 1234 41.2ms "
            "batch=b-01");
}

TEST(AccessLog, AJsonLineIsOneObject) {
  const std::string line = format_access(render_record(), LogFormat::json);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  const auto j = nlohmann::json::parse(line);
  EXPECT_EQ(j.at("request_id"), "job-42");
  EXPECT_EQ(j.at("status"), 200);
  EXPECT_EQ(j.at("bytes"), 1234);
  EXPECT_DOUBLE_EQ(j.at("duration_ms").get<double>(), 41.2);
  EXPECT_EQ(j.at("server_timing"), "faces_render;dur=20.000, total;dur=40.000");
  EXPECT_FALSE(j.contains("batch"));
  std::ostringstream off;
  write_access(off, render_record(), LogFormat::off);
  EXPECT_TRUE(off.str().empty());
}

TEST(AccessLog, RequestIdsAreTheClientsWhenSaneElseNew) {
  EXPECT_EQ(request_id("abc-123_X.y:z"), "abc-123_X.y:z");
  EXPECT_EQ(request_id(std::string(128, 'a')), std::string(128, 'a'));
  std::set<std::string> made;
  const std::vector<std::string> bad_ids = {"",  "has space", "a\nb", std::string(129, 'a'),
                                            "é", "a/b"};
  for (const std::string& bad : bad_ids) {
    const std::string id = request_id(bad);
    EXPECT_NE(id, bad);
    EXPECT_EQ(id.size(), 16u);
    EXPECT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos) << id;
    made.insert(id);
  }
  EXPECT_EQ(made.size(), 6u) << "made ids repeat";
}

}  // namespace
}  // namespace terrell::service
