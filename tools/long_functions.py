#!/usr/bin/env python3
"""Lists C++ function definitions longer than N lines.

    tools/long_functions.py [--max 80] [PATH ...]   (default PATH: src)

Scans *.cpp (and *.h with --headers) by brace matching, skipping comments,
string and character literals and preprocessor lines. A brace block at
namespace or class scope is a function when its header (the text since the
previous ';', '{' or '}') ends in ')' (plus const / noexcept / override /
a trailing return type) or holds a constructor's initialiser list. Lambdas
and blocks inside a function count towards that function. The length is
from the first line of the signature to the closing brace, inclusive.

Prints "LINES path:line name" for each function over --max lines, longest
first, and exits 0 (it reports; review decides).
"""
import argparse
import os
import re
import sys

SCOPE_RE = re.compile(r'^\s*(?:template\s*<[^{]*>\s*)?(namespace|class|struct|union|enum|extern\s*"C")\b')
FUNC_TAIL_RE = re.compile(
    r'\)\s*(?:const\s*|noexcept(?:\([^)]*\))?\s*|override\s*|final\s*|mutable\s*|&\s*|&&\s*)*'
    r'(?:->\s*[^{;]+)?$')
CTOR_INIT_RE = re.compile(r'\)\s*(?:noexcept\s*)?:(?!:)')
NAME_RE = re.compile(r'((?:[A-Za-z_~][A-Za-z_0-9]*\s*::\s*)*(?:operator\s*[^\s(]+|~?[A-Za-z_][A-Za-z_0-9]*))\s*(?:<[^()]*>)?\s*\($')


def strip_code(text):
    """Text with comments, literals and preprocessor lines blanked (newlines kept)."""
    out = []
    i, n = 0, len(text)
    line_start = True
    while i < n:
        c = text[i]
        if line_start and c in ' \t':
            out.append(c)
            i += 1
            continue
        if line_start and c == '#':
            # Preprocessor line, with continuations.
            while i < n and text[i] != '\n':
                if text[i] == '\\' and i + 1 < n and text[i + 1] == '\n':
                    out.append(' \n')
                    i += 2
                    continue
                out.append(' ')
                i += 1
            continue
        line_start = False
        if text.startswith('//', i):
            while i < n and text[i] != '\n':
                out.append(' ')
                i += 1
            continue
        if text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
            continue
        m = re.match(r'R"([^(\s]{0,16})\(', text[i:i + 20])
        if m and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == '_')):
            end = ')' + m.group(1) + '"'
            j = text.find(end, i + len(m.group(0)))
            j = n if j < 0 else j + len(end)
            out.append('""' + re.sub(r'[^\n]', ' ', text[i + 2:j]))
            i = j
            continue
        if c in '"\'':
            # A digit separator (1'000) is not a character literal.
            if c == "'" and i > 0 and text[i - 1].isalnum() and i + 1 < n and text[i + 1].isalnum():
                out.append(' ')
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != '\n':
                j += 2 if text[j] == '\\' else 1
            out.append(c + ' ' * (j - i - 1) + c)
            i = j + 1
            continue
        if c == '\n':
            line_start = True
        out.append(c)
        i += 1
    return ''.join(out)


def functions(path):
    """Yields (start_line, end_line, name) of each function definition in path."""
    with open(path, encoding='utf-8', errors='replace') as f:
        code = strip_code(f.read())
    # Stack of ('scope' | 'func' | 'block', start_line, name).
    stack = []
    header_start = 0
    line = 1
    for i, c in enumerate(code):
        if c == '\n':
            line += 1
            continue
        if c not in '{};':
            continue
        in_func = any(kind == 'func' for kind, _, _ in stack)
        if c == ';':
            if not in_func:
                header_start = i + 1
            continue
        if c == '{':
            if in_func:
                stack.append(('block', line, ''))
                continue
            header = code[header_start:i]
            flat = ' '.join(header.split())
            lead = len(header) - len(header.lstrip())
            first = line - header[lead:].count('\n')
            if SCOPE_RE.match(flat) and '(' not in flat.split('{')[0].split(':')[0]:
                stack.append(('scope', line, ''))
                header_start = i + 1
            elif flat and not flat.rstrip().endswith('=') and (FUNC_TAIL_RE.search(flat) or
                                                               CTOR_INIT_RE.search(flat)):
                paren = flat.find('(')
                m = NAME_RE.search(flat[:paren + 1])
                stack.append(('func', first, m.group(1).replace(' ', '') if m else flat[:paren].strip()))
            else:
                # An initialiser ({...} of a table, a member's brace init):
                # part of the surrounding header.
                stack.append(('block', line, ''))
            continue
        # '}'
        if not stack:
            header_start = i + 1
            continue
        kind, start, name = stack.pop()
        if kind == 'func':
            yield start, line, name
            header_start = i + 1
        elif kind == 'scope':
            header_start = i + 1
        # A closed initialiser block keeps accumulating the header.


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('paths', nargs='*', default=['src'])
    ap.add_argument('--max', type=int, default=80, help='report functions over this many lines')
    ap.add_argument('--headers', action='store_true', help='also scan *.h')
    args = ap.parse_args()
    exts = ('.cpp', '.h') if args.headers else ('.cpp',)
    files = []
    for p in args.paths:
        if os.path.isfile(p):
            files.append(p)
            continue
        for root, _, names in os.walk(p):
            files += [os.path.join(root, x) for x in names if x.endswith(exts)]
    rows = []
    for f in sorted(files):
        for start, end, name in functions(f):
            n = end - start + 1
            if n > args.max:
                rows.append((n, f, start, name))
    for n, f, start, name in sorted(rows, key=lambda r: (-r[0], r[1], r[2])):
        print(f'{n:4d} {f}:{start} {name}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
