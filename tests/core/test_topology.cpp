#include <gtest/gtest.h>

#include <set>

#include "fingertrack/core/topology.h"

using namespace ft;

TEST(Topology, NamesFollowTheSpec) {
  EXPECT_EQ(joint_name(joint_index(0, 0)), "Thumb_CMC");
  EXPECT_EQ(joint_name(joint_index(0, 2)), "Thumb_IP");
  EXPECT_EQ(joint_name(joint_index(1, 1)), "Index_PIP");
  EXPECT_EQ(joint_name(joint_index(4, 3)), "Pinky_Tip");
  std::set<std::string> names;
  for (int j = 0; j < kJoints; ++j) names.insert(joint_name(j));
  EXPECT_EQ(names.size(), 20u);
}

TEST(Topology, LabelsMatchCaseInsensitivelyAfterPrefix) {
  EXPECT_EQ(joint_from_label("Hand:Index_PIP"), joint_index(1, 1));
  EXPECT_EQ(joint_from_label("a:b:ring_dip"), joint_index(3, 2));
  EXPECT_EQ(joint_from_label("THUMB_TIP"), joint_index(0, 3));
  EXPECT_FALSE(joint_from_label("Index_PIPX"));
  EXPECT_FALSE(joint_from_label("Unlabeled:12"));
}

TEST(Topology, FingertipLabelsNameTheirFinger) {
  EXPECT_EQ(fingertip_from_label("Hand:Index_Tip"), 1);
  EXPECT_EQ(fingertip_from_label("thumb_tip"), 0);
  EXPECT_EQ(fingertip_from_label("little_tip"), 4);  // Qualisys' name of the pinky
  EXPECT_EQ(fingertip_from_label("PINKY_TIP"), 4);
  EXPECT_FALSE(fingertip_from_label("Index_DIP"));
  EXPECT_FALSE(fingertip_from_label("index_middle"));
  EXPECT_FALSE(fingertip_from_label("Foot_Tip"));
  EXPECT_FALSE(fingertip_from_label("Unlabeled:3"));
}

TEST(Topology, Layouts) {
  EXPECT_EQ(layout_joints(Layout::Train20).size(), 20u);
  const auto live = layout_joints(Layout::Live5);
  ASSERT_EQ(live.size(), 5u);
  for (int j : live) EXPECT_EQ(joint_level(j), kTipLevel);
  EXPECT_EQ(parse_layout("LIVE5"), Layout::Live5);
  EXPECT_THROW(parse_layout("live6"), std::invalid_argument);
}
