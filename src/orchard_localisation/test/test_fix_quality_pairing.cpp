// Tests of FixQualityPairing: a fix goes with the quality of the status of its own stamp,
// whichever of the two arrives first; it waits for it only as long as `wait` of stamps; a
// time jump back releases it; without any status stream fixes go at once with -1.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "orchard_localisation/fix_quality_pairing.hpp"

using orchard_localisation::FixQualityPairing;
using Released = std::vector<std::pair<std::string, int>>;

TEST(FixQualityPairing, AFixGoesWithTheStatusOfItsOwnStamp) {
  FixQualityPairing<std::string> p(0.3);
  // RTK float, then the first RTK-fixed fix arrives before its status.
  p.addStatus(1.0, 5);
  p.addFix(1.0, "a");
  EXPECT_EQ(p.release(), (Released{{"a", 5}}));
  p.addFix(1.1, "b");  // its status (quality 4) is still on its way
  EXPECT_TRUE(p.release().empty());
  EXPECT_EQ(p.waiting(), 1u);
  p.addStatus(1.1, 4);
  EXPECT_EQ(p.release(), (Released{{"b", 4}}));  // not the previous 5
  EXPECT_EQ(p.unpaired(), 0);
}

TEST(FixQualityPairing, AMissingStatusIsWaitedForOnlySoLong) {
  FixQualityPairing<std::string> p(0.3);
  p.addStatus(1.0, 4);
  p.addFix(1.0, "a");
  EXPECT_EQ(p.release().size(), 1u);
  p.addFix(1.1, "b");  // its status is lost
  p.addFix(1.2, "c");
  p.addStatus(1.2, 5);
  // b still waits (0.1 s of stamps < 0.3 s), and c behind it keeps the order.
  EXPECT_TRUE(p.release().empty());
  p.addFix(1.3, "d");
  p.addStatus(1.3, 5);
  EXPECT_TRUE(p.release().empty());
  p.addFix(1.5, "e");
  p.addStatus(1.5, 5);
  // 1.5 - 1.1 >= 0.3: b goes with the latest quality (counted), then c, d, e with theirs.
  EXPECT_EQ(p.release(), (Released{{"b", 5}, {"c", 5}, {"d", 5}, {"e", 5}}));
  EXPECT_EQ(p.unpaired(), 1);
}

TEST(FixQualityPairing, ATimeJumpBackReleasesAWaitingFix) {
  FixQualityPairing<std::string> p(0.3);
  p.addStatus(100.0, 4);
  p.addFix(100.1, "a");
  EXPECT_TRUE(p.release().empty());
  p.addStatus(5.0, 1);  // the bag loops
  EXPECT_EQ(p.release(), (Released{{"a", 1}}));
}

TEST(FixQualityPairing, WithoutAnyStatusFixesGoAtOnce) {
  FixQualityPairing<std::string> p(0.3);
  p.addFix(1.0, "a");
  p.addFix(1.1, "b");
  EXPECT_EQ(p.release(), (Released{{"a", -1}, {"b", -1}}));
  EXPECT_EQ(p.unpaired(), 0);
}
