// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Every element of the project through every state change, as gst-plugins-good's
 * tests/check/generic/states.c does: alone (no peers), up NULL -> READY -> PAUSED -> PLAYING
 * and down again, then the skipping transitions (NULL -> PAUSED, READY -> PLAYING, PLAYING ->
 * NULL), three times over. No transition may fail, no critical or warning may be logged (main()
 * fails on them), no object may leak (GST_TRACERS=leaks in ./setup.sh leaks). The elements that
 * need a file get one in a temporary directory; their defaults are used otherwise. */
#include <laser3d/calibration/model_files.h>
#include <laser3d/calibration/rig_file.h>
#include <laser3d/simulation/rig_scene.h>
#include <laser3d/geometry/line_models.h>

#include <gtest/gtest.h>

#include <gst/gst.h>

#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "test_util.h"

namespace {

using laser3d::test::TempDir;

/* Configuration an element cannot start without: a file to write, a model to load. */
const std::map<std::string, std::function<void(GstElement *, const TempDir &)>> kSetUp = {
    {"pointcloudsink",
     [](GstElement *e, const TempDir &dir) {
       g_object_set(e, "location", dir.file("states.ply").c_str(), nullptr);
     }},
    {"linetriangulate",
     [](GstElement *e, const TempDir &dir) {
       laser3d::save_model_file(laser3d::LinePolynomialModel{}, dir.file("poly.yaml"));
       g_object_set(e, "calibration-file", dir.file("poly.yaml").c_str(), nullptr);
     }},
    {"pipereport",
     [](GstElement *e, const TempDir &dir) {
       g_object_set(e, "location", dir.file("states.html").c_str(), nullptr);
     }},
    {"multiviewstereo",
     [](GstElement *e, const TempDir &dir) {
       laser3d::save_model_file(laser3d::synthetic_plus_rig(), dir.file("rig.yaml"));
       g_object_set(e, "rig-file", dir.file("rig.yaml").c_str(), nullptr);
     }},
};

/* The transition sequence of states.c's up-and-down and skipping tests. */
const GstState kSequence[] = {GST_STATE_READY, GST_STATE_PAUSED, GST_STATE_PLAYING,
                              GST_STATE_PAUSED, GST_STATE_READY, GST_STATE_NULL,
                              GST_STATE_PAUSED, GST_STATE_READY, GST_STATE_PLAYING,
                              GST_STATE_PAUSED, GST_STATE_NULL,  GST_STATE_PLAYING,
                              GST_STATE_NULL};

/* plugin -> elements, from tests/pipelines/test_inspect.sh's `[plugin]="a b"` table (the one list
 * a new plugin adds its elements to, docs/architecture.md), so this test knows which elements a
 * loaded plugin must bring without a second copy of the list. */
std::map<std::string, std::set<std::string>> inspect_table() {
  std::istringstream in(laser3d::test::read_file(laser3d::test::source_root() + "/tests/pipelines/test_inspect.sh"));
  std::map<std::string, std::set<std::string>> table;
  for (std::string line; std::getline(in, line);) {
    const size_t open = line.find("  ["), close = line.find("]=\"");
    if (open != 0 || close == std::string::npos) continue;
    const size_t end = line.find('"', close + 3);
    std::istringstream names(line.substr(close + 3, end - close - 3));
    for (std::string e; names >> e;) table[line.substr(3, close - 3)].insert(e);
  }
  return table;
}

TEST(States, EveryElementCyclesThroughEveryStateChange) {
  const auto factories = laser3d::test::project_factories();
  ASSERT_GE(factories.size(), 1u) << "no project plugin found";
  const auto table = inspect_table();
  ASSERT_GE(table.size(), 9u) << "tests/pipelines/test_inspect.sh's plugin table";
  /* every element that needs a set-up is a known element (a renamed one would be cycled with its
   * defaults while its set-up entry silently applies to nothing) */
  for (const auto &entry : kSetUp) {
    bool known = false;
    for (const auto &plugin : table) known = known || plugin.second.count(entry.first);
    EXPECT_TRUE(known) << "kSetUp names " << entry.first << ", which no plugin has";
  }
  TempDir dir;
  std::map<std::string, std::set<std::string>> cycled; /* plugin -> elements that did every change */
  for (GstElementFactory *factory : factories) {
    const std::string name = GST_OBJECT_NAME(factory);
    SCOPED_TRACE(name);
    const std::string plugin = gst_plugin_feature_get_plugin_name(GST_PLUGIN_FEATURE(factory));
    int changes = 0;
    GstElement *element = gst_element_factory_create(factory, nullptr);
    ASSERT_TRUE(element);
    gst_object_ref_sink(element);
    if (auto setup = kSetUp.find(name); setup != kSetUp.end()) setup->second(element, dir);
    GstBus *bus = gst_bus_new();
    gst_element_set_bus(element, bus);
    for (int round = 0; round < 3; ++round) {
      for (GstState target : kSequence) {
        const GstStateChangeReturn ret = gst_element_set_state(element, target);
        EXPECT_NE(ret, GST_STATE_CHANGE_FAILURE)
            << "-> " << gst_element_state_get_name(target) << " (round " << round << ")";
        if (ret != GST_STATE_CHANGE_FAILURE) ++changes;
        /* Sinks finish PAUSED only with a preroll buffer (ASYNC); everything else settles. */
        if (ret == GST_STATE_CHANGE_ASYNC) continue;
        GstState current = GST_STATE_VOID_PENDING;
        EXPECT_NE(gst_element_get_state(element, &current, nullptr, 5 * GST_SECOND),
                  GST_STATE_CHANGE_FAILURE);
        EXPECT_EQ(current, target) << "(round " << round << ")";
      }
    }
    EXPECT_EQ(gst_element_set_state(element, GST_STATE_NULL), GST_STATE_CHANGE_SUCCESS);
    /* A source alone may report that nothing is linked or that its missing peer accepts no
     * caps; any other error is a failure. */
    const bool source = std::string(gst_element_factory_get_metadata(
                            factory, GST_ELEMENT_METADATA_KLASS)).find("Source") != std::string::npos;
    while (GstMessage *m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR)) {
      GError *err = nullptr;
      gchar *debug = nullptr;
      gst_message_parse_error(m, &err, &debug);
      const bool unlinked =
          source && ((debug && std::string(debug).find("not-linked") != std::string::npos) ||
                     g_error_matches(err, GST_CORE_ERROR, GST_CORE_ERROR_NEGOTIATION));
      EXPECT_TRUE(unlinked) << err->message << " (" << (debug ? debug : "") << ")";
      g_clear_error(&err);
      g_free(debug);
      gst_message_unref(m);
    }
    gst_bus_set_flushing(bus, TRUE);
    gst_element_set_bus(element, nullptr);
    gst_object_unref(bus);
    gst_object_unref(element);
    if (changes == 3 * int(G_N_ELEMENTS(kSequence))) cycled[plugin].insert(name);
  }
  /* each loaded plugin brought exactly its listed elements, and every one of them did every
   * state change */
  for (const auto &plugin : cycled) {
    const auto listed = table.find(plugin.first);
    ASSERT_NE(listed, table.end()) << "plugin " << plugin.first << " is not in test_inspect.sh's table";
    EXPECT_EQ(plugin.second, listed->second) << "plugin " << plugin.first;
  }
  std::set<std::string> plugins;
  for (GstElementFactory *factory : factories)
    plugins.insert(gst_plugin_feature_get_plugin_name(GST_PLUGIN_FEATURE(factory)));
  EXPECT_EQ(plugins.size(), cycled.size()) << "a plugin none of whose elements cycled";
}

}  // namespace
