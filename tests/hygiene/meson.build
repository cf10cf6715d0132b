# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Source-tree rules that no compiler checks (docs/architecture.md, "Conventions"): no function
# over 150 lines outside GObject class_init property tables. The checker's own test runs first
# on sources of known lengths, so the tree check cannot pass by measuring nothing.
python3 = find_program('python3')
test('long_functions_checker', python3,
  args : [files('test_long_functions.py')],
  suite : 'hygiene')
test('long_functions', python3,
  args : [meson.project_source_root() / 'tools' / 'dev' / 'long-functions.py'],
  suite : 'hygiene')
