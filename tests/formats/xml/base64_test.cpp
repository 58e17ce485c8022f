#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "detail/base64.hpp"

using snapmc::formats::detail::base64_encode;
using snapmc::formats::detail::Base64Reader;

TEST(Base64, KnownVectors) {
  const std::pair<std::string, std::string> cases[] = {
      {"", ""}, {"f", "Zg=="}, {"fo", "Zm8="}, {"foo", "Zm9v"}, {"foob", "Zm9vYg=="}, {"fooba", "Zm9vYmE="},
      {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, enc] : cases) {
    std::string out;
    base64_encode(plain.data(), plain.size(), out);
    EXPECT_EQ(out, enc);
    std::string back(plain.size(), '\0');
    Base64Reader r(enc);
    EXPECT_TRUE(r.read(back.data(), back.size()));
    EXPECT_EQ(back, plain);
  }
}

TEST(Base64, RoundTripRandomWithWhitespaceAndChunks) {
  std::mt19937 rng(7);
  for (std::size_t n = 0; n < 70; ++n) {
    std::vector<std::uint8_t> data(n);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    std::string enc;
    base64_encode(data.data(), data.size(), enc);
    std::string spaced;
    for (std::size_t i = 0; i < enc.size(); ++i) {
      spaced += enc[i];
      if (i % 5 == 4) spaced += (i % 2 ? "\n  " : " ");
    }
    Base64Reader r(spaced);
    std::vector<std::uint8_t> back(n);
    // Read in uneven pieces: the reader must carry partial quanta over.
    std::size_t done = 0, step = 1;
    while (done < n) {
      const std::size_t k = std::min(step, n - done);
      ASSERT_TRUE(r.read(back.data() + done, k));
      done += k;
      step = step % 7 + 1;
    }
    EXPECT_EQ(back, data);
    std::uint8_t extra;
    EXPECT_FALSE(r.read(&extra, 1));
  }
}

TEST(Base64, SeparatelyPaddedRunsDecodeAsOneStream) {
  // VTK writes a compressed array's header and its blocks as separate base64 runs.
  const std::string a = "header!", b = "and the data";
  std::string enc;
  base64_encode(a.data(), a.size(), enc);
  base64_encode(b.data(), b.size(), enc);
  std::string back(a.size() + b.size(), '\0');
  Base64Reader r(enc);
  ASSERT_TRUE(r.read(back.data(), back.size()));
  EXPECT_EQ(back, a + b);
}

TEST(Base64, BadInputThrowsOrReportsShort) {
  char buf[16];
  Base64Reader bad("Zm9v*mFy");
  EXPECT_THROW((void)bad.read(buf, 6), std::invalid_argument);
  Base64Reader pad("Z===");
  EXPECT_THROW((void)pad.read(buf, 1), std::invalid_argument);
  Base64Reader shortr("Zm9v");
  EXPECT_FALSE(shortr.read(buf, 4));
  Base64Reader stop("Zm9v</DataArray>");  // decoding stops at the closing tag
  EXPECT_TRUE(stop.read(buf, 3));
  EXPECT_FALSE(stop.read(buf, 1));
}
