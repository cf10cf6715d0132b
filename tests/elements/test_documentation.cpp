// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Every element of the project is documented: gst-inspect metadata (long name, class,
 * description), pad templates, every property with a blurb that explains it, a sane range, static
 * strings; and a docs/elements/<name>.md page with an example launch line that mentions every
 * property. Runs over whatever plugins this build has. */
#include <gtest/gtest.h>

#include <gst/gst.h>

#include <cctype>
#include <set>
#include <string>

#include "test_util.h"

namespace {

/* A full stop between a lower-case letter or ')' and a capital: "... mm. The ..." (no
 * std::regex: GCC 12's <regex> trips -Wmaybe-uninitialized in the sanitizer build). */
bool has_second_sentence(const std::string &text) {
  for (size_t i = 1; i + 2 < text.size(); ++i) {
    const char before = text[i - 1];
    if (text[i] == '.' && text[i + 1] == ' ' && std::isupper(static_cast<unsigned char>(text[i + 2])) &&
        (std::islower(static_cast<unsigned char>(before)) || before == ')'))
      return true;
  }
  return false;
}

/* The page's property-table row of `prop`: "| `prop` | type, unit, [range] | default | ... |",
 * the first cell listing the property's name alone or with others ("| `x-min`, `x-max` |",
 * backticks optional); a word of the prose, "fit" or "speed", does not count. Every such row,
 * one a line (a message-field table may name it too); empty when the page has none. */
std::string property_row(const std::string &page, const std::string &prop) {
  std::string rows;
  for (size_t start = 0; start < page.size();) {
    size_t end = page.find('\n', start);
    if (end == std::string::npos) end = page.size();
    const std::string line = page.substr(start, end - start);
    start = end + 1;
    if (line.rfind("| ", 0) != 0) continue;
    const size_t cell_end = line.find(" |", 1);
    if (cell_end == std::string::npos) continue;
    const std::string cell = line.substr(2, cell_end - 2);
    for (size_t a = 0; a <= cell.size();) {
      size_t b = cell.find(',', a);
      if (b == std::string::npos) b = cell.size();
      std::string name = cell.substr(a, b - a);
      a = b + 1;
      while (!name.empty() && (name.front() == ' ' || name.front() == '`')) name.erase(0, 1);
      while (!name.empty() && (name.back() == ' ' || name.back() == '`')) name.pop_back();
      if (name == prop) {
        rows += rows.empty() ? line : "\n" + line;
        break;
      }
    }
  }
  return rows;
}

/* "[min, max]", "min .. max" or "min-max" (digits either side) on the row. A page may have
 * several rows naming it (a message-field table beside the property table): any of them. */
bool states_a_range(const std::string &row) {
  if (row.find('[') != std::string::npos || row.find("..") != std::string::npos) return true;
  for (size_t i = 1; i + 1 < row.size(); ++i)
    if (row[i] == '-' && std::isdigit(static_cast<unsigned char>(row[i - 1])) &&
        std::isdigit(static_cast<unsigned char>(row[i + 1])))
      return true;
  return false;
}

TEST(Documentation, PropertyRowIsFoundOnlyInTheTable) {
  const std::string page = "The fit runs per ring.\n| `fit` | boolean | true | the pipe fit |\n";
  EXPECT_EQ(property_row(page, "fit"), "| `fit` | boolean | true | the pipe fit |");
  EXPECT_EQ(property_row(page, "ring"), "") << "a word of the prose is not a row";
  EXPECT_EQ(property_row("x | `fit` | inline\n", "fit"), "") << "a row starts a line";
  EXPECT_EQ(property_row("| `a`, `fit` | double, [0, 1] | 0 | x |", "fit"), "| `a`, `fit` | double, [0, 1] | 0 | x |");
  EXPECT_EQ(property_row("| `a` | see `fit` | 0 | x |", "fit"), "") << "only the first cell names the property";
  EXPECT_EQ(property_row("| fit, model | enum | x | y |", "model"), "| fit, model | enum | x | y |");
  EXPECT_EQ(property_row("| fit-window | int, [1, 9] | 1 | y |", "fit"), "") << "a whole name, not a prefix";
  EXPECT_TRUE(states_a_range("| `a` | int, 0 .. 3 | 0 | x |"));
  EXPECT_FALSE(states_a_range("| `a` | uint | 0 | also every this many buffers |"));
  EXPECT_TRUE(states_a_range("| `a` | uint 1-256 | 1 | x |"));
  EXPECT_FALSE(states_a_range("| `tilt-x` | double | deg | R_y(tilt-y) |"));
}

TEST(Documentation, EveryElementIsDocumented) {
  const auto factories = laser3d::test::project_factories();
  ASSERT_FALSE(factories.empty()) << "no project plugin found under " << laser3d::test::build_root();
  for (GstElementFactory *factory : factories) {
    const std::string name = GST_OBJECT_NAME(factory);
    SCOPED_TRACE(name);
    for (const char *key : {GST_ELEMENT_METADATA_LONGNAME, GST_ELEMENT_METADATA_KLASS,
                            GST_ELEMENT_METADATA_DESCRIPTION, GST_ELEMENT_METADATA_AUTHOR}) {
      const gchar *value = gst_element_factory_get_metadata(factory, key);
      EXPECT_TRUE(value && *value) << key;
    }
    /* The klass is GStreamer's keywords only (design/draft-klass.md), so that applications
     * filtering the registry by them find our elements; no project-specific token. A page that
     * names the class names this one. */
    const std::string klass = gst_element_factory_get_metadata(factory, GST_ELEMENT_METADATA_KLASS);
    static const std::set<std::string> kStandardKlass = {
        "Source", "Sink", "Filter", "Converter", "Effect", "Analyzer", "Codec", "Encoder",
        "Decoder", "Payloader", "Depayloader", "Muxer", "Demuxer", "Parser", "Formatter",
        "Generic", "Bin", "Audio", "Video", "Image", "Text", "Subtitle", "Metadata", "Network",
        "RTP", "File", "Protocol", "Hardware", "Debug", "Visualization", "Device"};
    for (size_t start = 0; start <= klass.size();) {
      const size_t slash = std::min(klass.find('/', start), klass.size());
      const std::string token = klass.substr(start, slash - start);
      EXPECT_TRUE(kStandardKlass.count(token)) << "klass token '" << token << "' in " << klass;
      start = slash + 1;
    }
    const std::string named_page =
        laser3d::test::read_file(laser3d::test::source_root() + "/docs/elements/" + name + ".md");
    if (const size_t at = named_page.find("class `"); at != std::string::npos) {
      EXPECT_EQ(named_page.substr(at + 7, named_page.find('`', at + 7) - at - 7), klass)
          << "docs/elements/" << name << ".md names another class";
    }
    const std::string description =
        gst_element_factory_get_metadata(factory, GST_ELEMENT_METADATA_DESCRIPTION);
    /* "002 eq. 3": the documents cited by number are those of docs/references.md */
    static const std::string references =
        laser3d::test::read_file(laser3d::test::source_root() + "/docs/references.md");
    for (const char *document : {"000", "001", "002"}) {
      if (description.find(std::string(document) + " ") != std::string::npos ||
          description.find(std::string("(") + document + ")") != std::string::npos) {
        EXPECT_NE(references.find(std::string("## ") + document + "\n"), std::string::npos)
            << "docs/references.md cites " << document;
      }
    }
    EXPECT_GE(description.size(), 30u) << "description says what the element does";
    EXPECT_GT(gst_element_factory_get_num_pad_templates(factory), 0u) << "pad templates";

    GstElement *element = gst_element_factory_create(factory, nullptr);
    ASSERT_TRUE(element);
    guint n = 0;
    GParamSpec **specs = g_object_class_list_properties(G_OBJECT_GET_CLASS(element), &n);
    const std::string page =
        laser3d::test::read_file(laser3d::test::source_root() + "/docs/elements/" + name + ".md");
    EXPECT_FALSE(page.empty()) << "docs/elements/" << name << ".md";
    EXPECT_NE(page.find("gst-launch-1.0"), std::string::npos) << "example launch line";
    for (guint i = 0; i < n; ++i) {
      GParamSpec *spec = specs[i];
      /* only the element's own properties, not those of GstElement/GstBaseSrc/... */
      if (spec->owner_type != G_OBJECT_TYPE(element)) continue;
      const std::string prop = g_param_spec_get_name(spec);
      SCOPED_TRACE(prop);
      const gchar *blurb = g_param_spec_get_blurb(spec);
      EXPECT_TRUE(blurb && std::string(blurb).size() >= 20) << "blurb explains the property";
      /* One sentence with the unit and the special values; the formulas and the rest are in
       * docs/elements/<name>.md. */
      if (blurb) {
        const std::string text = blurb;
        EXPECT_LE(text.size(), 110u) << "one-sentence blurb: " << text;
        EXPECT_EQ(text.find('\n'), std::string::npos) << text;
        EXPECT_FALSE(has_second_sentence(text)) << "one sentence: " << text;
      }
      EXPECT_TRUE(g_param_spec_get_nick(spec) && *g_param_spec_get_nick(spec));
      EXPECT_TRUE(spec->flags & G_PARAM_STATIC_STRINGS) << "G_PARAM_STATIC_STRINGS";
      const std::string row = property_row(page, prop);
      EXPECT_FALSE(row.empty()) << "a row | `" << prop << "` | in the property table of docs/elements/" << name << ".md";
      if (G_IS_PARAM_SPEC_DOUBLE(spec)) {
        auto *d = G_PARAM_SPEC_DOUBLE(spec);
        EXPECT_LT(d->minimum, d->maximum);
        EXPECT_FALSE(d->minimum == -G_MAXDOUBLE && d->maximum == G_MAXDOUBLE) << "a real range";
      }
      if (G_IS_PARAM_SPEC_INT(spec)) {
        EXPECT_LT(G_PARAM_SPEC_INT(spec)->minimum, G_PARAM_SPEC_INT(spec)->maximum);
      }
      if (G_IS_PARAM_SPEC_INT64(spec)) {
        EXPECT_LT(G_PARAM_SPEC_INT64(spec)->minimum, G_PARAM_SPEC_INT64(spec)->maximum);
      }
      if (G_IS_PARAM_SPEC_UINT(spec)) {
        auto *u = G_PARAM_SPEC_UINT(spec);
        EXPECT_LT(u->minimum, u->maximum);
        EXPECT_LE(u->default_value, u->maximum);
        EXPECT_GE(u->default_value, u->minimum);
      }
      if (G_IS_PARAM_SPEC_UINT64(spec)) {
        auto *u = G_PARAM_SPEC_UINT64(spec);
        EXPECT_LT(u->minimum, u->maximum);
        EXPECT_LE(u->default_value, u->maximum);
        EXPECT_GE(u->default_value, u->minimum);
      }
      /* a writable number states its range on its row: "[min, max]" */
      if ((spec->flags & G_PARAM_WRITABLE) &&
          (G_IS_PARAM_SPEC_INT(spec) || G_IS_PARAM_SPEC_UINT(spec) || G_IS_PARAM_SPEC_INT64(spec) ||
           G_IS_PARAM_SPEC_UINT64(spec) || G_IS_PARAM_SPEC_DOUBLE(spec) || G_IS_PARAM_SPEC_FLOAT(spec))) {
        EXPECT_TRUE(states_a_range(row)) << "range on the row: " << row;
      }
    }
    g_free(specs);
    gst_object_unref(element);
  }
}

}  // namespace
