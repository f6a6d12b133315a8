#!/usr/bin/env python3
"""Modules of a crate that import each other, directly or round a loop.

    python3 bench/module_cycles.py [CRATE_DIR …]   (default: every crate in crates/)

A module is a file under src/ (`runner.rs` is `runner`, `robot/drives.rs` is `robot::drives`;
lib.rs and main.rs are the crate's root and not counted). An edge a → b is a path in a's code
(comments and doc comments aside) that names b: `crate::b…`, `super::…` resolved from a, or a
child module b of a by name. Prints each loop (a strongly connected group of two or more
modules) and exits 1 when there is one.
"""
import pathlib
import re
import sys

PATH = re.compile(r"\b(crate|super)((?:::[A-Za-z_][A-Za-z0-9_]*)+)")


def code_of(text):
    """The text without comments (line and block) and the contents of string and char literals."""
    out, i, n = [], 0, len(text)
    while i < n:
        c, two = text[i], text[i:i + 2]
        if two == "//":
            i = text.find("\n", i)
            i = n if i < 0 else i
        elif two == "/*":
            depth, i = 1, i + 2
            while i < n and depth:
                if text[i:i + 2] == "/*":
                    depth, i = depth + 1, i + 2
                elif text[i:i + 2] == "*/":
                    depth, i = depth - 1, i + 2
                else:
                    i += 1
        elif c == "r" and re.match(r'r#*"', text[i:]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            hashes = re.match(r'r(#*)"', text[i:]).group(1)
            end = text.find('"' + hashes, i + 2 + len(hashes))
            out.append('""')
            i = n if end < 0 else end + 1 + len(hashes)
        elif c == '"':
            i += 1
            while i < n and text[i] != '"':
                i += 2 if text[i] == "\\" else 1
            out.append('""')
            i += 1
        elif c == "'" and re.match(r"'(\\.[^']*|[^\\'])'", text[i:]):
            i += len(re.match(r"'(\\.[^']*|[^\\'])'", text[i:]).group(0))
            out.append("' '")
        else:
            out.append(c)
            i += 1
    return "".join(out)


def modules(src):
    mods = {}
    for f in sorted(src.rglob("*.rs")):
        rel = f.relative_to(src).with_suffix("")
        parts = list(rel.parts)
        if parts in (["lib"], ["main"]):
            continue
        if parts[-1] == "mod":
            parts = parts[:-1]
        mods["::".join(parts)] = f
    return mods


def resolve(parts, mods):
    """The longest module path that `parts` starts with."""
    for k in range(len(parts), 0, -1):
        name = "::".join(parts[:k])
        if name in mods:
            return name
    return None


def edges(mods):
    out = {m: set() for m in mods}
    for m, f in mods.items():
        code = code_of(f.read_text())
        here = m.split("::")
        for root, rest in PATH.findall(code):
            parts = rest.split("::")[1:]
            if root == "super":
                base = here[:-1]
                while parts and parts[0] == "super":
                    base, parts = base[:-1], parts[1:]
                parts = base + parts
            target = resolve(parts, mods)
            if target and target != m and not m.startswith(target + "::"):
                out[m].add(target)
        for child in re.findall(r"^\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;", code, flags=re.M):
            name = f"{m}::{child}"
            if name in mods and re.search(rf"\b{child}::", code):
                out[m].add(name)
    return out


def loops(graph):
    """Tarjan's strongly connected components with two or more members."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                found.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def main():
    top = pathlib.Path(__file__).resolve().parents[1]
    crates = [pathlib.Path(a) for a in sys.argv[1:]] or sorted((top / "crates").iterdir())
    bad = 0
    for c in crates:
        src = c / "src"
        if not src.is_dir():
            continue
        graph = edges(modules(src))
        for group in loops(graph):
            bad += 1
            pairs = [f"{a} → {b}" for a in group for b in sorted(graph[a]) if b in group]
            print(f"{c.name}: {', '.join(group)} import each other ({'; '.join(pairs)})")
    print(f"{bad} import loop(s) between modules")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
