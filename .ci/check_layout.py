#!/usr/bin/env python3
"""House rules that the compiler does not check, run by CI.

1. No import circles between the modules of any crate, at any level: for each module with
   submodules, an arrow runs from child A to child B when code inside A names a path inside
   B (`crate::...`, `super::...`, `self::...` resolved to absolute module paths). A strongly
   connected set of two or more children is a circle.
2. Forbidden arrows between named modules (for example: the drivers never import the
   simulator), also across crates (a module naming another crate, `imurig_sim::...`, or
   the crate's own re-export of it, `crate::sim::...` for `pub use imurig_sim as sim;`),
   and crates that must not depend on some crates of ours (the protocol crate on nothing
   but the units crate; the rig file and the simulator never on the recorder).
3. No source file over MAX_FILE_LINES lines.
4. No function over MAX_FN_LINES lines unless the `//` comment block right above it (above
   its attributes) says why it is long: the block must contain the word "long".

Usage: check_layout.py [ROOT]   (ROOT defaults to the repository root)
Exit status 1 and one line per finding when a rule is broken.
"""

from __future__ import annotations

import re
import sys
from collections import defaultdict
from pathlib import Path

MAX_FILE_LINES = 800
MAX_FN_LINES = 100

# (crate directory relative to the root, module prefix that must not import, forbidden target)
FORBIDDEN = [
    ("capture", "drivers", "sim"),
    ("capture", "protocol", "sim"),
    ("capture", "protocol", "drivers"),
]

# (crate directory, module prefix, crate name that module must not name): arrows between
# crates, for when a module of one crate must not reach into another crate at all.
FORBIDDEN_EXTERN = [
    ("capture", "drivers", "imurig_sim"),
    # The drivers take plain options, never the rig file (`rig_io` maps one onto the other).
    ("capture", "drivers", "imurig_rig"),
]

# (crate directory, dependency prefix): crates that must not depend on any crate of ours
# whose package name starts with the prefix (the protocol crate sits below everything but
# the units crate).
FORBIDDEN_DEPS = [
    ("capture/protocol", prefix)
    for prefix in ("imurig-capture", "imurig-sim", "imurig-rig", "imurig-demo", "imurig-core",
                   "imurig-pipeline", "imurig-report", "imurig-analyze", "imurig-schemas")
] + [
    # The rig file sits below the simulator and the recorder; the simulator below the
    # recorder (it never knows the drivers that talk to it).
    ("capture/rig", prefix)
    for prefix in ("imurig-capture", "imurig-sim", "imurig-demo", "imurig-pipeline",
                   "imurig-report", "imurig-analyze")
] + [
    ("capture/sim", prefix)
    for prefix in ("imurig-capture", "imurig-demo", "imurig-pipeline", "imurig-report",
                   "imurig-analyze")
]

# `pub use imurig_x as y;` in a crate root: `crate::y::...` names the crate imurig_x.
REEXPORT_RE = re.compile(r"^\s*pub\s+use\s+(imurig_\w+)\s+as\s+(\w+)\s*;", re.M)

USE_RE = re.compile(r"\b(crate|super|self)((?:::[A-Za-z_][A-Za-z0-9_]*)+)")
USE_GROUP_RE = re.compile(r"\buse\s+(crate|super|self)((?:::[A-Za-z_][A-Za-z0-9_]*)*)::\{")
FN_RE = re.compile(r"^\s*(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?fn\s+\w+")
MOD_DECL_RE = re.compile(r"^\s*(pub(\([^)]*\))?\s+)?mod\s+(\w+)\s*;", re.M)


def strip_comments_and_strings(text: str) -> str:
    """Remove comments and string literals, keeping line breaks."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if text.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif text.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    if text[i] == "\n":
                        out.append("\n")
                    i += 1
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'r(#*)"', text[i:])
            hashes = m.group(1)
            end = text.find('"' + hashes, i + len(m.group(0)))
            end = n if end < 0 else end + 1 + len(hashes)
            out.append("\n" * text.count("\n", i, end))
            out.append('""')
            i = end
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append("\n" * text.count("\n", i, j))
            out.append('""')
            i = j + 1
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:i + 4]):
            m = re.match(r"'(\\.|[^\\'])'", text[i:])
            out.append("' '")
            i += len(m.group(0))
        else:
            out.append(c)
            i += 1
    return "".join(out)


def module_path(src: Path, file: Path) -> list[str]:
    rel = file.relative_to(src).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return parts


def resolve(current: list[str], kind: str, rest: list[str], is_mod_file: bool) -> list[str]:
    if kind == "crate":
        return rest
    # `self` inside foo.rs or foo/mod.rs is module foo; `super` its parent.
    base = list(current)
    if kind == "super":
        base = base[:-1]
    while rest and rest[0] == "super":
        base = base[:-1]
        rest = rest[1:]
    return base + rest


def known_modules(src: Path) -> set[tuple[str, ...]]:
    mods = set()
    for f in src.rglob("*.rs"):
        p = module_path(src, f)
        for k in range(1, len(p) + 1):
            mods.add(tuple(p[:k]))
    return mods


def crate_edges(src: Path) -> dict[tuple[str, ...], set[tuple[str, ...]]]:
    """Map of module -> modules it names (absolute paths, trimmed to known modules)."""
    mods = known_modules(src)
    edges: dict[tuple[str, ...], set[tuple[str, ...]]] = defaultdict(set)
    for f in sorted(src.rglob("*.rs")):
        cur = module_path(src, f)
        is_mod_file = f.stem in ("mod", "lib", "main")
        text = strip_comments_and_strings(f.read_text(encoding="utf-8"))
        # Inline `#[cfg(test)] mod tests { ... }` blocks count as their file's module.
        targets = []
        for m in USE_RE.finditer(text):
            rest = [s for s in m.group(2).split("::") if s]
            targets.append(resolve(cur, m.group(1), rest, is_mod_file))
        for t in targets:
            # The longest known module prefix of the target path.
            best: tuple[str, ...] = ()
            for k in range(len(t), 0, -1):
                if tuple(t[:k]) in mods:
                    best = tuple(t[:k])
                    break
            if best:
                edges[tuple(cur)].add(best)
    return edges


def sccs(nodes: list[str], adj: dict[str, set[str]]) -> list[list[str]]:
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(adj.get(v, ())):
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
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in nodes:
        if v not in index:
            visit(v)
    return out


def circles(crate: str, src: Path) -> list[str]:
    edges = crate_edges(src)
    mods = known_modules(src)
    findings = []
    parents = {m[:-1] for m in mods} | {()}
    for parent in sorted(parents):
        children = sorted({m[len(parent)] for m in mods if len(m) > len(parent) and m[:len(parent)] == parent})
        if len(children) < 2:
            continue
        adj: dict[str, set[str]] = defaultdict(set)
        for a, targets in edges.items():
            if len(a) <= len(parent) or a[:len(parent)] != parent:
                continue
            for t in targets:
                if len(t) <= len(parent) or t[:len(parent)] != parent:
                    continue
                ca, cb = a[len(parent)], t[len(parent)]
                if ca != cb:
                    adj[ca].add(cb)
        for comp in sccs(children, adj):
            where = "::".join(parent) or "crate root"
            findings.append(f"{crate}: import circle in {where}: {' <-> '.join(comp)}")
    return findings


def forbidden(root: Path) -> list[str]:
    findings = []
    for crate_dir, frm, to in FORBIDDEN:
        src = root / crate_dir / "src"
        if not src.is_dir():
            continue
        for a, targets in crate_edges(src).items():
            if a[:1] == (frm,) and any(t[:1] == (to,) for t in targets):
                findings.append(f"{crate_dir}: module {'::'.join(a)} imports {to} (forbidden: {frm} -> {to})")
    return findings


def forbidden_extern(root: Path) -> list[str]:
    findings = []
    for crate_dir, frm, to in FORBIDDEN_EXTERN:
        src = root / crate_dir / "src"
        if not src.is_dir():
            continue
        aliases = [
            alias
            for lib in (src / "lib.rs", src / "main.rs") if lib.is_file()
            for name, alias in REEXPORT_RE.findall(lib.read_text(encoding="utf-8"))
            if name == to
        ]
        names = [re.escape(to)] + [r"crate::" + re.escape(a) for a in aliases]
        pat = re.compile(r"\b(?:" + "|".join(names) + r")::")
        for f in sorted(src.rglob("*.rs")):
            cur = module_path(src, f)
            if tuple(cur[:1]) != (frm,):
                continue
            if pat.search(strip_comments_and_strings(f.read_text(encoding="utf-8"))):
                findings.append(f"{crate_dir}: module {'::'.join(cur)} imports {to} (forbidden: {frm} -> {to})")
    for crate_dir, prefix in FORBIDDEN_DEPS:
        toml = root / crate_dir / "Cargo.toml"
        if not toml.is_file():
            continue
        for line in toml.read_text(encoding="utf-8").split("\n"):
            name = line.split("=")[0].strip().strip('"').split(".")[0]
            if name.startswith(prefix) and "=" in line and not line.lstrip().startswith("name"):
                findings.append(f"{crate_dir}: depends on {name} (forbidden: {crate_dir} must not depend on {prefix})")
    return findings


def long_functions(f: Path, lines: list[str]) -> list[str]:
    findings = []
    clean = strip_comments_and_strings("\n".join(lines)).split("\n")
    i = 0
    while i < len(clean):
        if FN_RE.match(clean[i]):
            start = i
            depth, opened, j = 0, False, i
            while j < len(clean):
                for ch in clean[j]:
                    if ch == "{":
                        depth += 1
                        opened = True
                    elif ch == "}":
                        depth -= 1
                if opened and depth <= 0:
                    break
                if not opened and clean[j].rstrip().endswith(";"):
                    break
                j += 1
            length = j - start + 1
            if opened and length > MAX_FN_LINES:
                k = start - 1
                while k >= 0 and lines[k].strip().startswith("#["):
                    k -= 1
                block = []
                while k >= 0 and lines[k].strip().startswith("//") and not lines[k].strip().startswith("///"):
                    block.append(lines[k])
                    k -= 1
                justified = any("long" in b.lower() for b in block)
                if not justified:
                    findings.append(f"{f}:{start + 1}: function of {length} lines (over {MAX_FN_LINES}) without a comment saying why")
            i = j + 1 if opened else i + 1
        else:
            i += 1
    return findings


def main() -> int:
    root = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent
    findings: list[str] = []
    srcs = []
    for toml in sorted(root.rglob("Cargo.toml")):
        if any(part in ("target", "fuzz", ".git") for part in toml.relative_to(root).parts):
            continue
        src = toml.parent / "src"
        if src.is_dir():
            srcs.append(src)
            findings += circles(str(toml.parent.relative_to(root)) or ".", src)
    findings += forbidden(root)
    findings += forbidden_extern(root)
    for src in srcs:
        for f in sorted(src.parent.rglob("*.rs")):
            rel = f.relative_to(root)
            if any(part in ("target",) for part in rel.parts):
                continue
            lines = f.read_text(encoding="utf-8").split("\n")
            if len(lines) > MAX_FILE_LINES:
                findings.append(f"{rel}: {len(lines)} lines (over {MAX_FILE_LINES})")
            findings += long_functions(rel, lines)
    for line in findings:
        print(line)
    print(f"layout: {len(findings)} finding(s) over {len(srcs)} crates")
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
