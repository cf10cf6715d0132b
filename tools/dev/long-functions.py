#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""Lists C/C++ function definitions longer than a limit (default 150 lines, the project's rule:
docs/architecture.md, "Conventions"). A function's length is the number of lines from its
signature's opening brace to the matching closing brace (a function-try-block's to the last
handler's); lambdas and local classes count towards the function that contains them. Operators
(operator(), operator[], ...) and explicit template specialisations (f<int>(...)) are functions
too. GObject class_init functions are exempt (their length is the property table). Exit status 1
when any function is too long.

  tools/dev/long-functions.py [--limit N] [--all] [PATH ...]     (default: the sources of the
                                                                  library, plugins and tools)
"""
import argparse
import os
import re
import sys

DEFAULT_PATHS = ['gst-libs', 'gst', 'ext', 'tools', 'tests']
KEYWORDS = {'if', 'for', 'while', 'switch', 'catch', 'return', 'sizeof', 'decltype',
            'alignof', 'static_assert', 'defined'}
EXEMPT = re.compile(r'_class_init$')
# the ':' that starts a member-initialiser list (not '::'), right after the parameter list
INIT_LIST = re.compile(r'\)\s*(?:noexcept\s*)?(?:try\s*)?:(?!:)')
# a head that ends inside a member-initialiser list at a brace-initialised member: a{x}
INIT_BRACE = re.compile(r'\)\s*(?:noexcept\s*)?(?:try\s*)?:(?!:)[^;{}]*[\w>]\s*$')
# the name before a parameter list: an operator (operator(), operator[], operator==, operator
# new[], a conversion operator), or an identifier, qualified or not, with template arguments
# (an explicit specialisation: template <> int f<int>(...), S<int>::g(...))
TEMPLATE_ARGS = r'(?:<(?:[^<>]|<(?:[^<>]|<[^<>]*>)*>)*>)?'
NAME = re.compile(r'(?<![\w~])(operator\s*(?:\(\s*\)|\[\s*\]|new\s*(?:\[\s*\])?|delete\s*(?:\[\s*\])?|'
                  r'[^\s\w(]+|[\w:]+[\s*&]*)|(?:[~\w]+' + TEMPLATE_ARGS + r'::)*[~\w]+' + TEMPLATE_ARGS + r')\s*$')
# a function-try-block: the head ends in `try`, the handlers follow the body
TRY = re.compile(r'\)\s*(?:(?:const|noexcept|override|final)\s*)*try\b(?:\s*:(?!:)[^;{}]*)?$')
CATCH = re.compile(r'^\s*catch\s*\(')


def strip(text):
    """Comments, string and character literals blanked out (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i)); i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        elif c == 'R' and text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(')' + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j])); i = j
        elif c in '"\'':
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == '\\' else 1
            j += 1
            out.append(c + ' ' * max(0, j - i - 2) + c); i = j
        elif c == '#' and (i == 0 or text[i - 1] == '\n'):
            # preprocessor line (with continuations): a macro's braces are not a body
            j = i
            while True:
                k = text.find('\n', j)
                if k < 0:
                    k = n; break
                if text[k - 1] != '\\':
                    break
                j = k + 1
            out.append(re.sub(r'[^\n]', ' ', text[i:k])); i = k
        else:
            out.append(c); i += 1
    return ''.join(out)


def function_name(head):
    """The name before the parameter list of a function head, or None if `head` (the text
    before an opening brace) is not a function definition."""
    head = head.rstrip()
    # function-try-block: name(...) [qualifiers] try { ... } catch (...) { ... }
    if head.endswith('try'):  # (a plain test: a regex with a leading \s* is quadratic on the
        head = re.sub(r'\btry$', '', head).rstrip()  # blanked-out comments)
    # constructor with a member-initialiser list: name(...) [noexcept] : a(x), b{y}
    m = INIT_LIST.search(head)
    if m:
        head = head[:m.start() + 1]
    # trailing qualifiers: const, noexcept, override, final, -> type, mutable
    head = re.sub(r'(\s*(const|noexcept|override|final|mutable|volatile|&|&&))+$', '', head)
    head = re.sub(r'\s*->\s*[\w:<>,\s*&]+$', '', head)
    if not head.endswith(')'):
        return None
    depth, i = 0, len(head) - 1
    while i >= 0:
        if head[i] == ')':
            depth += 1
        elif head[i] == '(':
            depth -= 1
            if depth == 0:
                break
        i -= 1
    if i < 0:
        return None
    # the name is at the end of what precedes the parameter list: search its last 200
    # characters only (the nested template-argument pattern is slow on a long head)
    m = NAME.search(head[max(0, i - 200):i])
    if not m:
        return None
    name = re.sub(r'\s+', ' ', m.group(1)).strip()
    last = name.split('::')[-1]
    if last in KEYWORDS or (name.endswith(']') and 'operator' not in name):
        return None
    before = head[:max(0, i - 200) + m.start()].rstrip()
    if before.endswith(('=', ',', '(', 'return', '[')):  # a call or initialiser, not a head
        return None
    if re.search(r'\]\s*$', head[:i]) and not name.startswith('operator'):  # lambda
        return None
    return name


def functions(path):
    text = strip(open(path, encoding='utf-8', errors='replace').read())
    stack = []  # (kind, name, start_line): kind True = function body, False = other, 'init', 'catch'
    line = 1
    last = 0  # start of the current statement head
    pending = None  # (name, start, end) of a function-try-block whose handlers may follow

    def in_function():
        return any(k in (True, 'try', 'catch') for k, _, _ in stack)

    for i, c in enumerate(text):
        if c == '\n':
            line += 1
        elif c == '{':
            head = text[last:i]
            if pending and not in_function():
                if CATCH.match(head):
                    stack.append(('catch', pending[0], pending[1]))
                    pending = None
                    last = i + 1
                    continue
                yield pending
                pending = None
            name = None
            if not in_function():  # only outermost bodies count
                if INIT_BRACE.search(head) and function_name(head):
                    # a{x} in a constructor's initialiser list: the head goes on after it
                    stack.append(('init', None, line))
                    continue
                name = function_name(head)
            if name is not None and 'try' in head and TRY.search(head.rstrip()):
                stack.append(('try', name, line))
            else:
                stack.append((name is not None, name, line))
            last = i + 1
        elif c == '}':
            if pending and not in_function():  # the scope around a function-try-block ends
                yield pending
                pending = None
            if stack:
                kind, name, start = stack.pop()
                if kind == 'init':
                    continue
                if kind in ('try', 'catch'):
                    pending = (name, start, line)  # a handler may come next
                elif kind:
                    yield name, start, line
            last = i + 1
        elif c == ';':
            if pending and not in_function():
                yield pending
                pending = None
            last = i + 1
    if pending:
        yield pending


def main():
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--limit', type=int, default=150)
    p.add_argument('--all', action='store_true', help='list every function with its length')
    p.add_argument('paths', nargs='*')
    a = p.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    paths = a.paths or [os.path.join(root, d) for d in DEFAULT_PATHS]
    files = []
    for p_ in paths:
        if os.path.isfile(p_):
            files.append(p_)
        for d, _, names in os.walk(p_):
            files += [os.path.join(d, f) for f in names if f.endswith(('.cpp', '.h', '.c'))]
    too_long = []
    for f in sorted(set(files)):
        for name, start, end in functions(f):
            length = end - start + 1
            rel = os.path.relpath(f, root)
            if a.all:
                print('%5d  %s:%d  %s' % (length, rel, start, name))
            if length > a.limit and not EXEMPT.search(name):
                too_long.append((length, rel, start, name))
    for length, rel, start, name in sorted(too_long, reverse=True):
        print('%s:%d: %s is %d lines (limit %d)' % (rel, start, name, length, a.limit))
    if too_long:
        print('%d function(s) over %d lines' % (len(too_long), a.limit), file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
