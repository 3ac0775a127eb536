"""The API's protobuf files as buf judges them: `buf lint api` with the rules
of api/buf.yaml (STANDARD, less the two that contradict resource-oriented
design), and `buf breaking` against the newest release tag (v*) of the
checkout, so that no release's API breaks without a test saying so. Without a
release tag there is nothing to break yet, and it says so. Skipped (exit 77)
where buf is not installed; deploy/install-deps.sh installs it where Go is.

    buf_lint_test.py --source-dir DIR [--buf PATH]
"""
import argparse
import os
import subprocess
import sys

from tessera_server import buf_argument, buf_missing

SKIPPED = 77
SECONDS = 120


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--source-dir", required=True)
    buf_argument(parser)
    args = parser.parse_args()
    if skipped := buf_missing("buf_lint_test", args.buf):
        print(skipped)
        return SKIPPED
    source = os.path.abspath(args.source_dir)
    lint = subprocess.run([args.buf, "lint", "api"], cwd=source, capture_output=True, text=True,
                          timeout=SECONDS)
    if lint.returncode != 0:
        print(f"buf_lint_test: FAILED: buf lint api: exit {lint.returncode}\n{lint.stdout}"
              f"{lint.stderr}")
        return 1
    tag = subprocess.run(["git", "describe", "--tags", "--abbrev=0", "--match", "v*"],
                         cwd=source, capture_output=True, text=True)
    if tag.returncode != 0:
        print("buf_lint_test: buf lint api passed; no release tag (v*) in the checkout, so "
              "no release's API to keep: buf breaking not run")
        return 0
    release = tag.stdout.strip()
    breaking = subprocess.run(
        [args.buf, "breaking", "api", "--against", f".git#tag={release},subdir=api"],
        cwd=source, capture_output=True, text=True, timeout=SECONDS)
    if breaking.returncode != 0:
        print(f"buf_lint_test: FAILED: the API breaks {release}'s:\n{breaking.stdout}"
              f"{breaking.stderr}")
        return 1
    print(f"buf_lint_test: buf lint api passed, and nothing of {release}'s API breaks")
    return 0


if __name__ == "__main__":
    sys.exit(main())
