// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Media types: caps round trips, refusals with reasons, buffer views and size checks. */
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>

#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <cmath>

using namespace laser3d;

namespace {

TEST(Media, PolarProfileCapsRoundTrip) {
  ProfileInfo info;
  info.samples = 720;
  info.geometry = ProfileGeometry::Polar;
  info.image_width = 720;
  info.image_height = 256;
  info.fps_n = 30;
  info.polar = PolarGrid{319.5, 239.5, 40.0, 0.75, -90.0, 0.5};
  info.undistorted = true;
  info.intrinsics = Intrinsics{375.5, 375.0, 319.5, 239.5};
  info.rectify_phi_deg = 1.0;
  info.rectify_omega_deg = 0.1;
  CapsPtr caps(info.to_caps());
  ASSERT_TRUE(gst_caps_is_fixed(caps.get()));
  CapsPtr tmpl(gst_caps_from_string(LASER3D_PROFILE_POLAR_CAPS));
  EXPECT_TRUE(gst_caps_can_intersect(caps.get(), tmpl.get()));
  std::string why;
  auto back = ProfileInfo::from_caps(caps.get(), &why);
  ASSERT_TRUE(back) << why;
  EXPECT_EQ(back->samples, 720);
  EXPECT_EQ(back->geometry, ProfileGeometry::Polar);
  EXPECT_EQ(back->fps_n, 30);
  EXPECT_EQ(back->polar->radius_step, 0.75);
  EXPECT_EQ(back->polar->angle_start_deg, -90.0);
  EXPECT_DOUBLE_EQ(back->polar->radius_at(10), 47.5);
  EXPECT_EQ(back->intrinsics->fy, 375.0);
  EXPECT_TRUE(back->undistorted);
  EXPECT_EQ(back->rectify_phi_deg, 1.0);
  EXPECT_EQ(back->buffer_size(), 720u * 16u);
}

TEST(Media, ProfileCapsRefusalsExplain) {
  std::string why;
  CapsPtr wrong_version(gst_caps_from_string(
      "application/x-laser-profile, version=(int)2, samples=(int)10, geometry=(string)rows, "
      "width=(int)640, height=(int)10"));
  EXPECT_FALSE(ProfileInfo::from_caps(wrong_version.get(), &why));
  EXPECT_NE(why.find("version 2"), std::string::npos) << why;
  CapsPtr no_polar(gst_caps_from_string(
      "application/x-laser-profile, version=(int)1, samples=(int)10, geometry=(string)polar, "
      "width=(int)10, height=(int)256"));
  EXPECT_FALSE(ProfileInfo::from_caps(no_polar.get(), &why));
  EXPECT_NE(why.find("center-x"), std::string::npos) << why;
  CapsPtr bad_geometry(gst_caps_from_string(
      "application/x-laser-profile, version=(int)1, samples=(int)10, geometry=(string)spiral, "
      "width=(int)10, height=(int)10"));
  EXPECT_FALSE(ProfileInfo::from_caps(bad_geometry.get(), &why));
  EXPECT_NE(why.find("geometry"), std::string::npos) << why;
  CapsPtr half_intrinsics(gst_caps_from_string(
      "application/x-laser-profile, version=(int)1, samples=(int)10, geometry=(string)rows, "
      "width=(int)10, height=(int)10, fx=(double)300"));
  EXPECT_FALSE(ProfileInfo::from_caps(half_intrinsics.get(), &why));
  /* issue 18: the analysed image's size is bounded (tables downstream are sized by it) */
  for (const char *size : {"width=(int)65537, height=(int)10", "width=(int)10, height=(int)2147483647",
                           "width=(int)0, height=(int)10"}) {
    CapsPtr huge(gst_caps_from_string((std::string("application/x-laser-profile, version=(int)1, "
                                                   "samples=(int)10, geometry=(string)rows, ") +
                                       size).c_str()));
    EXPECT_FALSE(ProfileInfo::from_caps(huge.get(), &why)) << size;
    EXPECT_NE(why.find("[1, 65536]"), std::string::npos) << why;
  }
  CapsPtr largest(gst_caps_from_string(
      "application/x-laser-profile, version=(int)1, samples=(int)10, geometry=(string)rows, "
      "width=(int)65536, height=(int)65536"));
  EXPECT_TRUE(ProfileInfo::from_caps(largest.get(), &why)) << why;
  /* hand-written caps with integers where doubles are meant are accepted */
  CapsPtr ints(gst_caps_from_string(
      "application/x-laser-profile, version=(int)1, samples=(int)10, geometry=(string)polar, "
      "width=(int)10, height=(int)256, center-x=(int)320, center-y=(int)240, "
      "radius-start=(int)0, radius-step=(int)1, angle-start=(int)0, angle-step=(int)36"));
  auto parsed = ProfileInfo::from_caps(ints.get(), &why);
  ASSERT_TRUE(parsed) << why;
  EXPECT_EQ(parsed->polar->center_x, 320.0);
}

TEST(Media, CloudCapsAndSizes) {
  CloudInfo info;
  info.organized = true;
  info.points = 720;
  info.frame = CloudFrame::Scan;
  CapsPtr caps(info.to_caps());
  std::string why;
  auto back = CloudInfo::from_caps(caps.get(), &why);
  ASSERT_TRUE(back) << why;
  EXPECT_EQ(back->points, 720);
  EXPECT_EQ(back->frame, CloudFrame::Scan);
  EXPECT_TRUE(back->accepts_size(720 * 20, &why));
  EXPECT_FALSE(back->accepts_size(719 * 20, &why));
  EXPECT_NE(why.find("719"), std::string::npos);
  EXPECT_FALSE(back->accepts_size(720 * 20 + 3, &why));
  CloudInfo loose;
  loose.organized = false;
  EXPECT_TRUE(loose.accepts_size(0, &why));
  EXPECT_TRUE(loose.accepts_size(13 * 20, &why));
  EXPECT_FALSE(loose.accepts_size(13 * 20 + 1, &why));
}

/* The field lists the RTP receivers hold network caps to (is_caps_field) cover every field
 * to_caps() writes with every optional part present, and nothing of the other type. */
TEST(Media, CapsFieldListsCoverWhatToCapsWrites) {
  ProfileInfo profile;
  profile.samples = 720;
  profile.geometry = ProfileGeometry::Polar;
  profile.image_width = 640;
  profile.image_height = 480;
  profile.fps_n = 30;
  profile.polar = PolarGrid{320, 240, 10, 0.5, 0, 0.5};
  profile.intrinsics = Intrinsics{600, 600, 320, 240};
  profile.rectify_phi_deg = 1;
  profile.rectify_omega_deg = 2;
  CloudInfo cloud;
  cloud.organized = true;
  cloud.points = 720;
  cloud.fps_n = 30;
  for (GstCaps *raw : {profile.to_caps(), cloud.to_caps()}) {
    CapsPtr caps(raw);
    const GstStructure *s = gst_caps_get_structure(caps.get(), 0);
    const std::string type = gst_structure_get_name(s);
    const char *other = type == kProfileMediaType ? kCloudMediaType : kProfileMediaType;
    int fields = gst_structure_n_fields(s);
    EXPECT_GE(fields, type == kProfileMediaType ? 19 : 5);
    for (int i = 0; i < fields; ++i) {
      const std::string name = gst_structure_nth_field_name(s, guint(i));
      EXPECT_TRUE(is_caps_field(type.c_str(), name)) << type << " " << name;
      if (name != "version" && name != "framerate") {
        EXPECT_FALSE(is_caps_field(other, name)) << other << " " << name;
      }
    }
  }
  EXPECT_FALSE(is_caps_field(kCloudMediaType, "x"));
  EXPECT_FALSE(is_caps_field("video/x-raw", "width"));
}

TEST(Media, NewBuffersAreEmptyRecords) {
  BufferPtr p(new_profile_buffer(5));
  {
    ProfileView v(p.get(), GST_MAP_READ);
    ASSERT_TRUE(v.valid());
    ASSERT_EQ(v.size(), 5u);
    for (const auto &s : v) {
      EXPECT_TRUE(std::isnan(s.position));
      EXPECT_EQ(s.flags, 0u);
      EXPECT_EQ(s.strength, 0.0f);
    }
  }
  BufferPtr c(new_cloud_buffer(3));
  CloudView v(c.get(), GST_MAP_READ);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_TRUE(std::isnan(v[2].x) && std::isnan(v[2].y) && std::isnan(v[2].z));
}

TEST(Media, ViewRejectsPartialRecords) {
  BufferPtr b(gst_buffer_new_allocate(nullptr, 17, nullptr));
  ProfileView v(b.get(), GST_MAP_READ);
  EXPECT_FALSE(v.valid());
  EXPECT_EQ(v.size(), 0u);
}

TEST(Meta, PolarRangesTravelWithBufferCopies) {
  register_metas();
  BufferPtr b(gst_buffer_new_allocate(nullptr, 16, nullptr));
  GBytes *ranges = make_column_ranges({{0, 10}, {2, 5}, {1, 0}});
  attach_polar_valid_ranges(b.get(), ranges);
  g_bytes_unref(ranges);
  BufferPtr copy(gst_buffer_copy(b.get()));
  GBytes *found = find_polar_valid_ranges(copy.get());
  ASSERT_TRUE(found);
  gsize size = 0;
  const auto *r = static_cast<const ColumnRange *>(g_bytes_get_data(found, &size));
  ASSERT_EQ(size, 3 * sizeof(ColumnRange));
  EXPECT_EQ(r[1].first, 2);
  EXPECT_EQ(r[1].last, 5);
  EXPECT_GT(r[2].first, r[2].last);
  /* tagged as pixel positions of this frame (video, size, orientation) */
  const GstMeta *meta = reinterpret_cast<const GstMeta *>(
      gst_buffer_get_custom_meta(copy.get(), kPolarValidMeta));
  ASSERT_TRUE(meta);
  for (const char *tag : {GST_META_TAG_VIDEO_STR, GST_META_TAG_VIDEO_SIZE_STR,
                          GST_META_TAG_VIDEO_ORIENTATION_STR})
    EXPECT_TRUE(gst_meta_api_type_has_tag(meta->info->api, g_quark_from_string(tag))) << tag;
  /* a part of the buffer is other pixels: the region copy drops them */
  BufferPtr part(gst_buffer_copy_region(b.get(), GST_BUFFER_COPY_ALL, 4, 8));
  EXPECT_EQ(find_polar_valid_ranges(part.get()), nullptr);
  /* the other metas are not about pixels: no tags */
  attach_scan_position(b.get(), 12.5);
  const GstMeta *scan =
      reinterpret_cast<const GstMeta *>(gst_buffer_get_custom_meta(b.get(), kScanPositionMeta));
  ASSERT_TRUE(scan);
  EXPECT_EQ(gst_meta_api_type_get_tags(scan->info->api), nullptr);
}

}  // namespace
