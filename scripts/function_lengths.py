#!/usr/bin/env python3
"""Lengths of the C++ functions under the given directories (a brace counter, no compiler needed).

    scripts/function_lengths.py [--max N] [--top K] DIR...

Prints every function longer than N lines (default 120) as FILE:LINE NAME LINES and exits 1 if
there is one; --top K also lists the K longest. A function's length counts the lines from its
signature to its closing brace; lambdas and local classes count towards the function they are in.
"""
import argparse
import pathlib
import re
import sys

CONTAINER = re.compile(r'^\s*(template\s*<.*>\s*)?(namespace|class|struct|union|enum|extern)\b', re.S)
CONTROL = re.compile(r'^\s*(if|for|while|switch|catch|do|else|try|return)\b')


def strip(text):
    """Preprocessor lines, comments, string and character literals blanked (newlines kept, so line
    numbers hold)."""
    text = re.sub(r'^[ \t]*#(?:[^\n]*\\\n)*[^\n]*', lambda m: '\n' * m.group(0).count('\n'), text,
                  flags=re.M)
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append('\n' * text.count('\n', i, j))
            i = j
        elif c == 'R' and text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == '_')):
            k = text.find('(', i)
            delim = ')' + text[i + 2:k] + '"'
            j = text.find(delim, k)
            j = n if j < 0 else j + len(delim)
            out.append('""' + '\n' * text.count('\n', i, j))
            i = j
        elif c in '"\'':
            if c == "'" and i > 0 and text[i - 1].isalnum():  # digit separator 1'000
                out.append(c)
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == '\\' else 1
            out.append(c + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return ''.join(out)


def is_function(header):
    h = header.strip()
    if not h or CONTAINER.match(h) or CONTROL.match(h) or '(' not in h:
        return False
    if re.search(r'=\s*$', h) or h.endswith(']'):  # an initialiser, a lambda at namespace scope
        return False
    first = h.index('(')
    if '=' in h[:first] and 'operator' not in h[:first]:
        return False
    return True


def name_of(header):
    h = header.strip()
    m = re.search(r'([~\w:]+(?:operator\s*[^\s(]+)?)\s*\(', h)
    return m.group(1) if m else h[:40]


def functions(path):
    text = strip(path.read_text(errors='replace'))
    stack = []  # per open brace: 'container' | 'function' | 'inner'
    header, header_line = [], 1
    init_list = False
    results = []
    line = 1
    starts = {}
    i = 0
    while i < len(text):
        c = text[i]
        if c == '\n':
            line += 1
        if c in ';{}' and not (c == '{' and init_list and header and re.search(r'[\w>]\s*$', ''.join(header))):
            in_function = any(k == 'function' for k in stack)
            if c == '{':
                h = ''.join(header)
                if in_function:
                    stack.append('inner')
                elif is_function(h):
                    stack.append('function')
                    starts[len(stack)] = (header_line, name_of(h))
                else:
                    stack.append('container' if CONTAINER.match(h) or not h.strip() else 'inner')
            elif c == '}':
                kind = stack.pop() if stack else 'container'
                if kind == 'function':
                    start, name = starts.pop(len(stack) + 1)
                    results.append((start, name, line - start + 1))
            header, init_list = [], False
            header_line = line
            i += 1
            continue
        if c == '{':  # an init-list brace of a constructor: part of the header
            depth, j = 0, i
            while j < len(text):
                depth += {'{': 1, '}': -1}.get(text[j], 0)
                if text[j] == '\n':
                    line += 1
                if depth == 0:
                    break
                j += 1
            header.append(text[i:j + 1])
            i = j + 1
            continue
        if not header and not c.isspace():
            header_line = line
        header.append(c)
        if c == ':' and not in_function_stack(stack):
            h = ''.join(header)
            if re.search(r'\)\s*(noexcept\s*)?:$', h) and not h.rstrip().endswith('::'):
                init_list = True
        i += 1
    return results


def in_function_stack(stack):
    return any(k == 'function' for k in stack)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('dirs', nargs='+')
    ap.add_argument('--max', type=int, default=120)
    ap.add_argument('--top', type=int, default=0)
    args = ap.parse_args()
    found = []
    for d in args.dirs:
        for p in sorted(pathlib.Path(d).rglob('*')):
            if p.suffix in ('.cpp', '.hpp', '.h', '.cc'):
                found += [(n, str(p), s, name) for s, name, n in functions(p)]
    found.sort(reverse=True)
    for n, p, s, name in found[:args.top]:
        print(f'{p}:{s} {name} {n}')
    long = [f for f in found if f[0] > args.max]
    if long:
        print(f'{len(long)} function(s) longer than {args.max} lines:')
        for n, p, s, name in long:
            print(f'  {p}:{s} {name} {n}')
        return 1
    print(f'every function of {len(found)} is at most {args.max} lines')
    return 0


if __name__ == '__main__':
    sys.exit(main())
