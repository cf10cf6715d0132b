/* libFuzzer target: arbitrary records through rtppolarpay ! rtppolardepay must come back bit
 * for bit, with caps equal to the sender's, for any MTU the payloader accepts.
 *
 * Input: [mtu:2 big-endian][flags:1][records...]: MTU = 68 + value % 8933 (68..9000); flags
 * bit 0 = cloud (else profile), bit 1 = unorganized cloud; the rest is cut to whole records
 * (at most 8192). */
#include "fuzz_common.h"

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/check/gstharness.h>

#include <cstdint>
#include <cstring>
#include <vector>

using namespace laser3d;

extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  laser3d::fuzz::init_gstreamer();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 3) return 0;
  const guint mtu = 68 + ((guint(data[0]) << 8 | data[1]) % 8933);
  const bool cloud = data[2] & 1, unorganized = cloud && (data[2] & 2);
  const size_t record = cloud ? sizeof(CloudPoint) : sizeof(ProfileSample);
  const size_t count = std::min<size_t>((size - 3) / record, 8192);
  if (count == 0 && !unorganized) return 0;
  CapsPtr caps;
  if (cloud) {
    CloudInfo info;
    info.organized = !unorganized;
    info.points = unorganized ? 0 : int(count);
    caps.reset(info.to_caps());
  } else {
    ProfileInfo info;
    info.samples = int(count);
    info.image_width = int(count);
    info.image_height = 1 + data[2];
    info.polar = PolarGrid{data[2] * 0.37, 1.0 / (1 + data[2]), 0, 0.5, -180, 0.5};
    info.geometry = ProfileGeometry::Polar;
    caps.reset(info.to_caps());
  }
  std::vector<uint8_t> records(data + 3, data + 3 + count * record);

  GstHarness *h = gst_harness_new_parse("rtppolarpay name=pay ! rtppolardepay");
  GstElement *pay = gst_bin_get_by_name(GST_BIN(h->element), "pay");
  g_object_set(pay, "mtu", mtu, nullptr);
  gst_object_unref(pay);
  gst_harness_set_src_caps(h, gst_caps_ref(caps.get()));
  GstBuffer *in = gst_buffer_new_allocate(nullptr, records.size(), nullptr);
  if (!records.empty()) gst_buffer_fill(in, 0, records.data(), records.size());
  GST_BUFFER_PTS(in) = 12345;
  if (gst_harness_push(h, in) != GST_FLOW_OK) laser3d::fuzz::fail("push refused");
  GstBuffer *out = gst_harness_try_pull(h);
  if (!out) laser3d::fuzz::fail("frame lost without loss");
  CapsPtr got(gst_pad_get_current_caps(h->sinkpad));
  if (!got || !gst_caps_is_equal(got.get(), caps.get())) laser3d::fuzz::fail("caps differ");
  if (gst_buffer_get_size(out) != records.size()) laser3d::fuzz::fail("size differs");
  if (!records.empty() && gst_buffer_memcmp(out, 0, records.data(), records.size()) != 0)
    laser3d::fuzz::fail("records differ");
  gst_buffer_unref(out);
  gst_harness_teardown(h);
  return 0;
}
