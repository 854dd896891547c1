#!/usr/bin/env python3
"""Regenerates (or checks) the generated metric tables of docs/reproduction/*.md.

Each page holds blocks

    <!-- generated: labctl compare PRESET --markdown -->
    | joint | controller | ... |
    <!-- end generated -->

whose table is exactly what `labctl compare PRESET --markdown` prints. Without
--check the blocks are rewritten in place; with --check nothing is written and
the exit code is 1 when a block differs from what the code prints (the diff is
shown). --presets restricts both to some presets (CTest checks a fast subset on
every CI run; `scripts/reproduction_docs.py --check` checks them all).

    scripts/reproduction_docs.py --labctl build/bin/labctl            # rewrite every page
    scripts/reproduction_docs.py --labctl build/bin/labctl --check    # compare only
"""
import argparse
import difflib
import pathlib
import re
import subprocess
import sys

BLOCK = re.compile(r"(<!-- generated: labctl compare (\S+) --markdown -->\n)(.*?)(<!-- end generated -->)", re.S)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    root = pathlib.Path(__file__).resolve().parent.parent
    ap.add_argument("--labctl", default=str(root / "build" / "bin" / "labctl"))
    ap.add_argument("--docs", default=str(root / "docs" / "reproduction"))
    ap.add_argument("--check", action="store_true", help="compare only; exit 1 on a difference")
    ap.add_argument("--presets", default="", help="comma-separated presets (default: every generated block)")
    args = ap.parse_args()
    only = {p for p in args.presets.split(",") if p}

    printed = {}

    def compare(preset):
        if preset not in printed:
            run = subprocess.run([args.labctl, "compare", preset, "--markdown"], capture_output=True, text=True)
            # A preset whose run diverges exits 3 but still prints its table (the status column says so).
            if run.returncode not in (0, 3):
                sys.exit(f"labctl compare {preset} --markdown exited {run.returncode}:\n{run.stderr}")
            printed[preset] = run.stdout
        return printed[preset]

    failed, seen = False, set()
    for page in sorted(pathlib.Path(args.docs).glob("*.md")):
        text = page.read_text()

        def replace(m):
            nonlocal failed
            preset = m.group(2)
            if only and preset not in only:
                return m.group(0)
            seen.add(preset)
            want = compare(preset)
            if m.group(3) != want:
                if args.check:
                    failed = True
                    diff = difflib.unified_diff(m.group(3).splitlines(), want.splitlines(),
                                                f"{page.name} (doc)", f"labctl compare {preset} --markdown", lineterm="")
                    print("\n".join(diff))
            return m.group(1) + want + m.group(4)

        new = BLOCK.sub(replace, text)
        if not args.check and new != text:
            page.write_text(new)
            print(f"updated {page}")
    missing = only - seen
    if missing:
        sys.exit(f"no generated block for: {', '.join(sorted(missing))}")
    if failed:
        print("\nThe tables above differ from what the code prints: run scripts/reproduction_docs.py to "
              "regenerate them, and check the prose of those pages against the new numbers.")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
