#!/usr/bin/env python3
"""Module cycles of a Rust crate: the graph of `crate::` / `super::` paths between its modules.

Usage:
    scripts/module_cycles.py [SRC_DIR] [--depth N] [--tests] [--edges]

SRC_DIR defaults to sim-core/src. Each .rs file is a module (`a/b.rs` and `a/b/mod.rs` are
`a::b`); a path `crate::a::b::Item` in it is an edge to module `a::b`. Nodes are the modules cut
to their first N segments (default 1: the top-level folders and modules), so an edge inside one
folder is not counted at depth 1. Comments (doc links included) are ignored, and so is test-only
code (`#[cfg(test)]` items and the files of `#[cfg(test)] mod x;`) unless --tests is given.
An edge between a module and its own ancestor (a `mod.rs` re-exporting its children) is not
counted.

Prints every strongly connected component of more than one node with the edges inside it and
one file:line witnessing each, then "cycles: N". The exit status is 1 when there is a cycle.
"""

import argparse
import os
import re
import sys


def strip_comments(text):
    """The text with // and /* */ comments blanked (line breaks kept), strings left alone."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            i = j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append(text[i : j + 1])
            i = j + 1
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and not re.match(r"\w", text[i - 1]):
            hashes = re.match(r"r(#*)\"", text[i:]).group(1)
            end = '"' + hashes
            j = text.find(end, i + 2 + len(hashes))
            j = n if j < 0 else j + len(end)
            out.append(text[i:j])
            i = j
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:i + 4]):
            m = re.match(r"'(\\.|[^\\'])'", text[i:])
            out.append(m.group(0))
            i += len(m.group(0))
        else:
            out.append(c)
            i += 1
    return "".join(out)


def strip_tests(text):
    """Blank `#[cfg(test)]` items; return (text, names of `#[cfg(test)] mod x;` files)."""
    test_mods = []
    while True:
        m = re.search(r"#\[cfg\(test\)\]", text)
        if not m:
            return text, test_mods
        i = m.end()
        n = len(text)
        # the item: up to its `;` or its balanced `{ }`
        j, depth = i, 0
        while j < n:
            if text[j] == "{":
                depth += 1
            elif text[j] == "}":
                depth -= 1
                if depth == 0:
                    j += 1
                    break
            elif text[j] == ";" and depth == 0:
                item = text[i:j]
                mm = re.search(r"\bmod\s+(\w+)\s*$", item)
                if mm:
                    test_mods.append(mm.group(1))
                j += 1
                break
            j += 1
        text = text[: m.start()] + "\n" * text.count("\n", m.start(), j) + text[j:]


def module_of(rel):
    parts = rel[:-3].split(os.sep)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return tuple(parts)


def use_paths(text, i):
    """The paths of the use tree starting at text[i] (after `crate::`), as segment tuples."""
    paths = []

    def tree(i, prefix):
        segs = list(prefix)
        while True:
            m = re.match(r"\s*([A-Za-z_]\w*|\{)", text[i:])
            if not m:
                paths.append(tuple(segs))
                return i
            if m.group(1) == "{":
                i += m.end()
                while True:
                    i = tree(i, segs)
                    m2 = re.match(r"\s*(,|\})", text[i:])
                    if not m2:
                        return i
                    i += m2.end()
                    if m2.group(1) == "}":
                        return i
                    if re.match(r"\s*\}", text[i:]):
                        i += re.match(r"\s*\}", text[i:]).end()
                        return i
            segs.append(m.group(1))
            i += m.end()
            m3 = re.match(r"\s*::", text[i:])
            if not m3:
                paths.append(tuple(segs))
                return i
            i += m3.end()

    tree(i, ())
    return paths


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("src", nargs="?", default="sim-core/src")
    ap.add_argument("--depth", type=int, default=1)
    ap.add_argument("--tests", action="store_true", help="count test-only code too")
    ap.add_argument("--edges", action="store_true", help="print every edge")
    a = ap.parse_args()

    files = {}
    for root, _, names in os.walk(a.src):
        for name in names:
            if name.endswith(".rs"):
                rel = os.path.relpath(os.path.join(root, name), a.src)
                files[rel] = open(os.path.join(root, name), encoding="utf-8").read()
    modules = {module_of(rel) for rel in files}

    texts, excluded = {}, set()
    for rel, raw in files.items():
        text = strip_comments(raw)
        if not a.tests:
            text, test_mods = strip_tests(text)
            for t in test_mods:
                excluded.add(module_of(rel) + (t,))
        texts[rel] = text
    # inline modules: `mod x {`
    for rel, text in texts.items():
        for m in re.finditer(r"\bmod\s+(\w+)\s*\{", text):
            modules.add(module_of(rel) + (m.group(1),))

    def resolve(path):
        """The longest prefix of `path` that is a module."""
        for k in range(len(path), 0, -1):
            if path[:k] in modules:
                return path[:k]
        return ()

    edges = {}
    for rel, text in sorted(texts.items()):
        src = module_of(rel)
        if any(src[: len(e)] == e for e in excluded):
            continue
        for m in re.finditer(r"(?<![\w:])(crate|super|self)::", text):
            base = {"crate": (), "super": src[:-1], "self": src}[m.group(1)]
            j = m.end()
            while text.startswith("super::", j):
                base, j = base[:-1], j + len("super::")
            line = text.count("\n", 0, m.start()) + 1
            for p in use_paths(text, j):
                dst = resolve(base + p)
                s, d = src[: a.depth], dst[: a.depth]
                if not s or not d or s == d or s[: len(d)] == d or d[: len(s)] == s:
                    continue
                edges.setdefault((s, d), f"{os.path.join(a.src, rel)}:{line}")

    nodes = sorted({n for e in edges for n in e})
    succ = {n: sorted(d for (s, d) in edges if s == n) for n in nodes}
    name = "::".join
    if a.edges:
        for (s, d), where in sorted(edges.items()):
            print(f"{name(s)} -> {name(d)}  ({where})")

    # Tarjan's strongly connected components
    index, low, stack, on, sccs = {}, {}, [], set(), []
    sys.setrecursionlimit(10000)

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in succ[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            sccs.append(sorted(comp))

    for v in nodes:
        if v not in index:
            visit(v)
    cycles = [c for c in sccs if len(c) > 1]
    for c in cycles:
        print("cycle: " + ", ".join(name(n) for n in c))
        inside = set(c)
        for (s, d), where in sorted(edges.items()):
            if s in inside and d in inside:
                print(f"    {name(s)} -> {name(d)}  ({where})")
    print(f"cycles: {len(cycles)}  ({a.src}, depth {a.depth}, "
          f"{'with' if a.tests else 'without'} tests, {len(nodes)} modules)")
    return 1 if cycles else 0


if __name__ == "__main__":
    sys.exit(main())
