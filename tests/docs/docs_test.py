#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Checks the documentation's links (ctest `docs_links`).

  docs_test.py ROOT                      every relative link and #anchor in README.md, docs/*.md and the
                                         READMEs under clients/ and server/ resolves; every docs/*.md
                                         starts with a table of contents
  docs_test.py --write-toc FILE.md...    rewrites each file's "Contents:" list from its ## and ### headings
                                         (after adding or renaming sections)
  docs_test.py ROOT --old-readme FILE    also: every paragraph of FILE (an older README.md) appears in the
                                         new README.md or docs/*.md (a one-off check for a reorganisation,
                                         not part of the ctest entry)

Anchors are GitHub's: the heading's text lower-cased, punctuation other than '-' and '_' dropped, spaces
turned into '-', and a repeated heading gets '-1', '-2', ... Links inside code (fenced blocks, `spans`)
are not links. Pictures under docs/images/ may be missing only while docs/images/ does not exist (they are
made by docs/make-pictures.sh, which needs `meshadapt render`); each must then be named in that script.
Exit 0 when everything resolves, 1 with one line per problem otherwise.
"""
import glob
import os
import re
import sys

FENCE = re.compile(r'^\s*(```|~~~)')
LINK = re.compile(r'!?\[((?:[^\[\]]|\[[^\[\]]*\])*)\]\(\s*<?([^)\s>]*)>?(?:\s+"[^"]*")?\s*\)')
HEADING = re.compile(r'^(#{1,6})\s+(.*?)\s*#*\s*$')


def strip_code(lines):
    """Yields (line number, text) outside fenced code blocks, inline code spans blanked."""
    fence = False
    for n, line in enumerate(lines, 1):
        if FENCE.match(line):
            fence = not fence
            continue
        if not fence:
            yield n, re.sub(r'`[^`]*`', lambda m: ' ' * len(m.group(0)), line)


def github_anchor(text):
    text = re.sub(r'!?\[([^\]]*)\]\([^)]*\)', r'\1', text)  # a link in a heading keeps its text
    text = text.replace('`', '').strip().lower()
    text = re.sub(r'[^\w\- ]', '', text)
    return text.replace(' ', '-')


def headings(lines):
    """Yields (level, text, GitHub anchor) for each heading outside code blocks."""
    seen = {}
    for _, line in strip_code(lines):
        m = HEADING.match(line)
        if not m:
            continue
        a = github_anchor(m.group(2))
        k = seen.get(a, 0)
        seen[a] = k + 1
        yield len(m.group(1)), m.group(2), a if k == 0 else '%s-%d' % (a, k)


def anchors_of(path, cache={}):
    if path not in cache:
        with open(path, encoding='utf-8') as f:
            cache[path] = set(a for _, _, a in headings(f.read().split('\n')))
    return cache[path]


def doc_files(root):
    files = [os.path.join(root, 'README.md')]
    files += sorted(glob.glob(os.path.join(root, 'docs', '*.md')))
    files += sorted(glob.glob(os.path.join(root, 'server', 'README.md')))
    files += sorted(glob.glob(os.path.join(root, 'clients', '*', 'README.md')))
    return [f for f in files if os.path.isfile(f)]


def check_links(root):
    problems = []
    images = os.path.join(root, 'docs', 'images')
    script = os.path.join(root, 'docs', 'make-pictures.sh')
    script_text = open(script, encoding='utf-8').read() if os.path.isfile(script) else ''
    for path in doc_files(root):
        rel = os.path.relpath(path, root)
        lines = open(path, encoding='utf-8').read().split('\n')
        kept = dict(strip_code(lines))  # link text may run over lines: match on the whole text
        text = '\n'.join(kept.get(n, '') for n in range(1, len(lines) + 1))
        for m in LINK.finditer(text):
            n = text.count('\n', 0, m.start()) + 1
            target = m.group(2)
            if not target or re.match(r'[a-z][a-z0-9+.-]*:', target):  # http:, https:, mailto:
                continue
            file_part, hash_sign, anchor = target.partition('#')
            if hash_sign and not anchor:
                problems.append('%s:%d: %s: an empty anchor' % (rel, n, target))
                continue
            dest = os.path.normpath(os.path.join(os.path.dirname(path), file_part)) if file_part else path
            where = '%s:%d: %s' % (rel, n, target)
            if not os.path.exists(dest):
                pending = (os.path.dirname(dest) == images and not os.path.isdir(images)
                           and os.path.basename(dest) in script_text)
                if not pending:
                    problems.append('%s: no such file %s' % (where, os.path.relpath(dest, root)))
                continue
            if anchor:
                if not dest.endswith('.md'):
                    problems.append('%s: an anchor into a file that is not Markdown' % where)
                elif anchor not in anchors_of(dest):
                    problems.append('%s: %s has no heading with anchor #%s' %
                                    (where, os.path.relpath(dest, root), anchor))
    for path in sorted(glob.glob(os.path.join(root, 'docs', '*.md'))):
        head = open(path, encoding='utf-8').read().split('\n')[:12]
        if not any(l.startswith('Contents') for l in head):
            problems.append('%s: no table of contents ("Contents:") in its first lines' %
                            os.path.relpath(path, root))
    return problems


def normalise(text):
    text = re.sub(r'!?\[((?:[^\[\]]|\[[^\[\]]*\])*)\]\([^)\s]*\)', r'\1', text)  # links -> their text
    text = re.sub(r'(?<![*\w])\*(?!\*)((?:[^*\n]|\n(?!\n))+?)\*(?![*\w])', r'\1', text)  # *emphasis*
    text = re.sub(r'^#+\s+', '', text, flags=re.M)  # heading levels change when sections move
    text = re.sub(r'^\s*[*-]\s+', '', text, flags=re.M)  # a list item may become a section
    return ' '.join(text.split())


def paragraphs(text):
    out, cur, fence = [], [], False
    for line in text.split('\n'):
        if FENCE.match(line):
            fence = not fence
        if not fence and not line.strip() and not FENCE.match(line):
            if cur:
                out.append('\n'.join(cur))
            cur = []
        else:
            cur.append(line)
    if cur:
        out.append('\n'.join(cur))
    return out


def check_old_readme(root, old_path):
    new = '\n'.join(open(p, encoding='utf-8').read() for p in doc_files(root))
    new_norm = normalise(new)
    new_lines = set(normalise(l) for l in new.split('\n'))
    old = paragraphs(open(old_path, encoding='utf-8').read())
    verbatim, by_lines, missing = 0, 0, []
    for p in old:
        if normalise(p) in new_norm:
            verbatim += 1
            continue
        lost = [l for l in p.split('\n') if normalise(l) and normalise(l) not in new_norm
                and normalise(l) not in new_lines]
        if lost:
            missing.append((p, lost))
        else:
            by_lines += 1
    print('old README: %d paragraphs; %d found as they were, %d found line by line, %d changed or lost' %
          (len(old), verbatim, by_lines, len(missing)))
    for p, lost in missing:
        print('--- paragraph starting %r; lines not found:' % p.split('\n')[0][:80])
        for l in lost:
            print('    ' + l)
    return ['%d paragraph(s) of %s not found' % (len(missing), old_path)] if missing else []


def write_toc(path):
    lines = open(path, encoding='utf-8').read().split('\n')
    start = next(i for i, l in enumerate(lines[:12]) if l.startswith('Contents'))
    end = start + 1
    while end < len(lines) and (not lines[end].strip() or lines[end].lstrip().startswith('* [')):
        end += 1
    toc = ['%s* [%s](#%s)' % ('  ' * (level - 2), text.replace('`', ''), a)
           for level, text, a in headings(lines) if level in (2, 3)]
    lines[start:end] = [lines[start], ''] + toc + ['']
    with open(path, 'w', encoding='utf-8') as f:
        f.write('\n'.join(lines))


def main(argv):
    if len(argv) > 2 and argv[1] == '--write-toc':
        for path in argv[2:]:
            write_toc(path)
        return 0
    if len(argv) not in (2, 4) or (len(argv) == 4 and argv[2] != '--old-readme'):
        print(__doc__, file=sys.stderr)
        return 2
    root = os.path.abspath(argv[1])
    problems = check_links(root)
    if len(argv) == 4:
        problems += check_old_readme(root, argv[3])
    for p in problems:
        print(p)
    print('docs_test: %d file(s), %s' % (len(doc_files(root)), 'ok' if not problems else
                                         '%d problem(s)' % len(problems)))
    return 1 if problems else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
