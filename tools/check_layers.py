#!/usr/bin/python3
"""Check that #include "lpm/<concern>/..." edges point down the layer order (docs/architecture.md).

Usage: tools/check_layers.py [REPO]      exit 0 if every upward edge is in KNOWN, 1 otherwise

An upward edge not in KNOWN fails (a new violation). So does an edge in KNOWN that no longer
exists: remove it from the list, so that the list only ever shrinks.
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
    ["forces"],
    ["failure"],
    ["solver"],
    ["output"],
    ["app"],
]
# Upward edges that exist today (docs/architecture.md says why and where they are going).
KNOWN = {
    ("output", "app"),  # checkpoint, snapshot, profiles read the model and the run state
}

INCLUDE = re.compile(r'#include\s+"lpm/([a-z_]+)/')


def main():
    repo = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    level = {c: i for i, layer in enumerate(LAYERS) for c in layer}
    edges = {}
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
                if level[target] > level[concern]:
                    edges.setdefault((concern, target), []).append(f"{path}:{line_no}")
    failed = False
    for edge, where in sorted(edges.items()):
        if edge not in KNOWN:
            failed = True
            print(f"check_layers: new upward include {edge[0]} -> {edge[1]}: " + ", ".join(where))
    for edge in sorted(KNOWN - set(edges)):
        failed = True
        print(f"check_layers: {edge[0]} -> {edge[1]} is gone: remove it from KNOWN")
    print(f"check_layers: {len(edges)} known upward edge(s), " + ("FAILED" if failed else "ok"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
