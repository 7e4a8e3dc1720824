// Issue 14 items 5, 7, 12: hostile JSON input. Every problem is an InputError naming the field (exit 2 in the
// tools), never an nlohmann exception (exit 3), a wrapped integer or a value that crashes a solver later.
#include <gtest/gtest.h>

#include "common/check.h"
#include "io/groundtruth.h"
#include "io/json_util.h"
#include "io/observations.h"

namespace rigrecon::io {
namespace {

std::string Obs(const std::string& utime, const std::string& uv, const std::string& size = "[640, 480]") {
  return R"({"format":"rigrecon.observations/1","cameras":[{"id":"a","image_size":)" + size +
         R"(}],"frames":[{"utime":)" + utime + R"(,"camera":"a","points":{"1:0":)" + uv + "}}]}";
}

void ExpectInputError(const std::string& text, const std::string& fragment) {
  try {
    ParseObservations(text, "obs.json");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(HostileIo, AbsurdObservationsAreInputErrors) {
  EXPECT_NO_THROW(ParseObservations(Obs("10", "[1.5, 2]")));
  ExpectInputError(Obs("10", "[1e308, 2]"), "absurdly large (1e+308)");
  ExpectInputError(Obs("10", "[-1e308, -1e308]"), "absurdly large");
  ExpectInputError(Obs("10", "[6500, 2]"), "absurdly far outside the image");  // > 10 image widths
  ExpectInputError(Obs("10", "[3, 2e6]", "[640, 480]"), "absurdly far outside");
  ExpectInputError(Obs("10", "[1e309, 2]"), "invalid JSON");  // nlohmann: out_of_range, was exit 3
  ExpectInputError(Obs("18446744073709551615", "[1, 2]"), "outside 0..2^62");
  ExpectInputError(Obs("-5", "[1, 2]"), "outside 0..2^62");
  ExpectInputError(Obs("10", "[1, 2]", "[1e308, 480]"), "image_size");
  ExpectInputError(Obs("10", "[1, 2]", "[640.5, 480]"), "image_size");
  ExpectInputError(Obs("10", "[1, 2]", "[0, 480]"), "image_size");
  // Without an image size only the absolute bound applies.
  const std::string no_size = R"({"format":"rigrecon.observations/1","cameras":[{"id":"a"}],
      "frames":[{"utime":1,"camera":"a","points":{"p":[20000, 3]}}]})";
  EXPECT_NO_THROW(ParseObservations(no_size));
}

TEST(HostileIo, AbsurdMatrixEntriesAreInputErrors) {
  // rigrecon-eval used to score a camera with P = 1e308 as error 0.
  EXPECT_THROW(JsonToMatrix(Json::parse("[[1e308, 0], [0, 1]]"), 2, 2, "P"), InputError);
  EXPECT_THROW(JsonToVector(Json::parse("[1, -1e101]"), 2, "v"), InputError);
  EXPECT_NO_THROW(JsonToVector(Json::parse("[1e99, -1e-300]"), 2, "v"));
}

TEST(HostileIo, GroundTruthTypeErrorsAreInputErrors) {
  const std::string head = R"({"format":"rigrecon.groundtruth/1","cameras":[],)";
  EXPECT_THROW(ParseGroundTruth(head + R"("object":{"frames":[{"utime":"soon"}]}})", "gt"), InputError);
  EXPECT_THROW(ParseGroundTruth(head + R"("object":{"frames":[{"utime":18446744073709551615}]}})", "gt"), InputError);
  EXPECT_THROW(ParseGroundTruth(head + R"("object":{"tag_size":"big"}})", "gt"), InputError);
  EXPECT_THROW(ParseGroundTruth(head + R"("world":{"reference_tag":-4}})", "gt"), InputError);
  EXPECT_THROW(ParseGroundTruth(head + R"("world":{"tag_ids":[4294967297]}})", "gt"), InputError);
  EXPECT_NO_THROW(ParseGroundTruth(head + R"("world":{"reference_tag":20,"tag_ids":[20]}})", "gt"));
}

TEST(HostileIo, InvalidUtf8IsReplacedNotThrown) {
  Json j;
  j["name"] = std::string("m_\xff.png");
  std::string text;
  ASSERT_NO_THROW(text = DumpJson(j));
  EXPECT_EQ(text, "{\"name\":\"m_\xef\xbf\xbd.png\"}");
  Observations obs;
  obs.cameras.push_back({std::string("c\xc3"), 640, 480, std::nullopt, {}});
  EXPECT_NO_THROW(ObservationsToJson(obs));
}

}  // namespace
}  // namespace rigrecon::io
