#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""Checks tools/dev/long-functions.py on sources whose function lengths are known, so that the
hygiene test (which runs it over the tree) cannot pass by measuring nothing."""
import importlib.util
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CHECKER = os.path.join(ROOT, 'tools', 'dev', 'long-functions.py')
spec = importlib.util.spec_from_file_location('long_functions', CHECKER)
checker = importlib.util.module_from_spec(spec)
spec.loader.exec_module(checker)


def body(lines):
    """A function body of exactly `lines` lines, opening and closing brace included."""
    return '{\n' + ''.join('  x += %d;\n' % i for i in range(lines - 2)) + '}\n'


def definitions(source):
    with tempfile.NamedTemporaryFile('w', suffix='.cpp', delete=False) as f:
        f.write(source)
    try:
        return [(name, end - start + 1) for name, start, end in checker.functions(f.name)]
    finally:
        os.unlink(f.name)


failures = []


def expect(what, got, want):
    if got != want:
        failures.append('%s: got %r, want %r' % (what, got, want))


src = ('namespace ns {\nstruct S {\n  int a, b;\n  S(int v) : a(v), b{v} ' + body(4) +
       '  S() noexcept : a{0}, b(1) ' + body(5) + '};\n'
       'static int plain(int x) ' + body(150) +
       'int S::member(const char *s) const ' + body(151) +
       'void with_lambda() {\n  auto f = [](int v) {\n    return v;\n  };\n'
       '  const char *brace = "{{{";  /* } */\n  // }\n  f(1);\n}\n'
       'static void gst_thing_class_init(GstThingClass *klass) ' + body(300) + '}\n')
found = definitions(src)
got = dict(found)
expect('constructors with initialiser lists', sorted(v for k, v in found if k == 'S'), [4, 5])
expect('150-line function', got.get('plain'), 150)
expect('151-line member function', got.get('S::member'), 151)
expect('lambda, braces in a string and in comments', got.get('with_lambda'), 8)
expect('class_init', got.get('gst_thing_class_init'), 300)
expect('no other definitions', sorted(k for k, _ in found),
       sorted(['S', 'S', 'plain', 'S::member', 'with_lambda', 'gst_thing_class_init']))

# operators, explicit template specialisations and function-try-blocks are functions too
src2 = ('namespace ns {\nstruct F {\n  bool operator()(int v) const ' + body(151) +
        '  int &operator[](size_t i) ' + body(6) +
        '  bool operator==(const F &o) const noexcept ' + body(7) +
        '  explicit operator bool() const ' + body(8) + '};\n'
        'template <typename T> T twice(T v) ' + body(9) +
        'template <> int twice<int>(int v) ' + body(152) +
        'template <> std::vector<std::pair<int, int>> S<std::map<int, int>>::get<2>(int a) ' + body(10) +
        'int guarded(int v) try ' + body(153) + 'catch (const std::exception &e) ' + body(5) +
        'catch (...) ' + body(3) +
        'F::F(int v) try : a(v) ' + body(11) + 'catch (...) ' + body(4) +
        'int after(int v) ' + body(12) + '}  // namespace ns\n'
        'void last() try ' + body(13) + 'catch (...) ' + body(2))
found2 = definitions(src2)
got2 = dict(found2)
expect('operator()', got2.get('operator()'), 151)
expect('operator[]', got2.get('operator[]'), 6)
expect('operator==', got2.get('operator=='), 7)
expect('conversion operator', got2.get('operator bool'), 8)
expect('function template', got2.get('twice'), 9)
expect('explicit specialisation', got2.get('twice<int>'), 152)
expect('specialised member of a specialised class', got2.get('S<std::map<int, int>>::get<2>'), 10)
# a function-try-block: from the body's brace to the last handler's (153 + 5 + 3 lines)
expect('function-try-block', got2.get('guarded'), 153 + 5 + 3)
expect('constructor function-try-block', got2.get('F::F'), 11 + 4)
expect('the function after a try-block', got2.get('after'), 12)
expect('try-block at the end of the file', got2.get('last'), 13 + 2)
expect('no other definitions (handlers are not functions)', sorted(k for k, _ in found2),
       sorted(['operator()', 'operator[]', 'operator==', 'operator bool', 'twice', 'twice<int>',
               'S<std::map<int, int>>::get<2>', 'guarded', 'F::F', 'after', 'last']))

# the command: exit 1 naming exactly the function over the limit (class_init exempt)
with tempfile.TemporaryDirectory() as d:
    path = os.path.join(d, 'sample.cpp')
    with open(path, 'w') as f:
        f.write(src)
    run = subprocess.run([sys.executable, CHECKER, path], capture_output=True, text=True)
    expect('exit status with a 151-line function', run.returncode, 1)
    expect('reported functions', [l.split(': ')[1] for l in run.stdout.splitlines()],
           ['S::member is 151 lines (limit 150)'])
    with open(path, 'w') as f:
        f.write('int ok() ' + body(150))
    run = subprocess.run([sys.executable, CHECKER, path], capture_output=True, text=True)
    expect('exit status at the limit', (run.returncode, run.stdout), (0, ''))

for f in failures:
    print('FAIL', f)
sys.exit(1 if failures else 0)
