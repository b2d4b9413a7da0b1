#!/usr/bin/python3
"""Check that #include "lpm/<concern>/..." edges point down the layer order (docs/architecture.md).

Usage: tools/check_layers.py [REPO]          exit 0 if every upward edge is in KNOWN, 1 otherwise
       tools/check_layers.py --graph [REPO]  also print every edge between concerns (with the
                                             number of includes), top layer first

An upward edge not in KNOWN fails (a new violation). So does an edge in KNOWN that no longer
exists: remove it from the list, so that the list only ever shrinks. Also fails: a concern
outside SCENE_READERS that includes the whole scene (config/scene.hpp) instead of its parts
(config/specs.hpp).
"""
import pathlib
import re
import sys

# Bottom to top. Concerns on one line are one layer (they may include each other).
LAYERS = [
    ["core"],
    ["material"],
    ["config"],
    ["lattice", "bonds", "loading"],
    ["distributed"],
    ["forces"],
    ["failure"],
    ["solver"],
    ["output"],
    ["app"],
]
# Upward edges that exist today. None: the list only ever shrinks, and it is empty.
KNOWN = set()

# The only concerns that may include the whole scene; the layers below take its parts.
SCENE_READERS = {"config", "output", "app"}
SCENE_HEADER = "lpm/config/scene.hpp"

INCLUDE = re.compile(r'#include\s+"lpm/([a-z_]+)/')


def main():
    args = sys.argv[1:]
    graph = "--graph" in args
    args = [a for a in args if a != "--graph"]
    repo = pathlib.Path(args[0] if args else ".")
    level = {c: i for i, layer in enumerate(LAYERS) for c in layer}
    edges = {}
    counts = {}
    scene_includes = []
    for root in ("src", "include/lpm"):
        for path in sorted((repo / root).rglob("*.[ch]pp")):
            concern = path.relative_to(repo / root).parts[0]
            if concern not in level:
                print(f"check_layers: {path}: concern '{concern}' is in no layer")
                return 1
            for line_no, line in enumerate(path.read_text().splitlines(), 1):
                m = INCLUDE.match(line.strip())
                if not m:
                    continue
                target = m.group(1)
                if target not in level:
                    print(f"check_layers: {path}:{line_no}: unknown concern '{target}'")
                    return 1
                if SCENE_HEADER in line and concern not in SCENE_READERS:
                    scene_includes.append(f"{path}:{line_no}")
                if target != concern:
                    counts[(concern, target)] = counts.get((concern, target), 0) + 1
                if level[target] > level[concern]:
                    edges.setdefault((concern, target), []).append(f"{path}:{line_no}")
    if graph:
        for concern in sorted(level, key=lambda c: (-level[c], c)):
            targets = sorted((t for (c, t) in counts if c == concern),
                             key=lambda t: (-level[t], t))
            print(f"{concern:8} -> " + ", ".join(f"{t} ({counts[(concern, t)]})" for t in targets))
    failed = False
    for edge, where in sorted(edges.items()):
        if edge not in KNOWN:
            failed = True
            print(f"check_layers: new upward include {edge[0]} -> {edge[1]}: " + ", ".join(where))
    for edge in sorted(KNOWN - set(edges)):
        failed = True
        print(f"check_layers: {edge[0]} -> {edge[1]} is gone: remove it from KNOWN")
    if scene_includes:
        failed = True
        print("check_layers: the whole scene included below output (take config/specs.hpp's "
              "parts instead): " + ", ".join(scene_includes))
    print(f"check_layers: {len(edges)} upward edge(s), {len(KNOWN)} known, "
          + ("FAILED" if failed else "ok"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
