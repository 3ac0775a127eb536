"""The README's HTTP API examples run as they are written: the shell block of
its "### HTTP API" section, against a fresh tessera-server.

The block has three kinds of lines: `export TESSERA=... TESSERA_KEY=...`
(the address and the bearer token, which this test sets itself), the
`build/bin/tessera-server ...` line (started here with its `--listen`
on a free port) and `curl` lines, each with the HTTP status it answers
first in its trailing comment (`# 201 ...`). Each curl line runs in bash
in that order; its exit status must be 0 and its HTTP status the one
written. Every operation of api/openapi.yaml must have a curl line.

    readme_examples_test.py --bin-dir DIR --source-dir DIR --work DIR
"""

import argparse
import os
import re
import shlex
import shutil
import string
import subprocess
import sys

from tessera_server import TOKEN, TesseraServer

SECTION = "### HTTP API"
VARIABLES = {"TESSERA", "TESSERA_KEY"}
# A curl line may wait for a frame (10 s by default); none may take longer.
CURL_SECONDS = 30


def block_lines(readme):
    """The logical lines (continuations joined) of the section's sh block."""
    lines = readme.split("\n")
    if SECTION not in lines:
        raise SystemExit(f"README.md: no '{SECTION}' section")
    start = lines.index(SECTION) + 1
    block = None
    for number in range(start, len(lines)):
        line = lines[number]
        if line.startswith("#") and not line.startswith("```"):
            break  # the next heading
        if block is None and line == "```sh":
            block = []
        elif block is not None and line == "```":
            break
        elif block is not None:
            block.append((number + 1, line))
    if not block:
        raise SystemExit(f"README.md: no ```sh block in '{SECTION}'")
    out = []
    for number, line in block:
        if out and out[-1][1].endswith("\\"):
            out[-1] = (out[-1][0], out[-1][1][:-1] + " " + line.strip())
        elif line.strip():
            out.append((number, line))
    return out


def split_comment(line):
    """(command, comment) of a shell line: the comment starts at a '#' outside
    quotes that begins a word."""
    quote = None
    for i, c in enumerate(line):
        if quote:
            if c == quote:
                quote = None
        elif c in "'\"":
            quote = c
        elif c == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip(), line[i + 1:].strip()
    return line.rstrip(), ""


def operations(openapi):
    """(METHOD, path template) of every operation in api/openapi.yaml."""
    out = []
    path = None
    in_paths = False
    for line in openapi.split("\n"):
        if not line.startswith(" ") and line.strip():
            in_paths = line == "paths:"
            continue
        if not in_paths:
            continue
        if m := re.fullmatch(r"  (/\S*):", line):
            path = m.group(1)
        elif m := re.fullmatch(r"    (get|put|post|delete|patch|head|options):.*", line):
            out.append((m.group(1).upper(), path))
    if not out:
        raise SystemExit("api/openapi.yaml: no operations under paths:")
    return out


def request_of(words):
    """(METHOD, path) a curl command's words ask for."""
    method = None
    has_data = False
    url = None
    for i, word in enumerate(words):
        if word in ("-X", "--request") and i + 1 < len(words):
            method = words[i + 1]
        elif word in ("-d", "--data", "--data-binary", "--data-raw"):
            has_data = True
        elif word.startswith("$TESSERA/"):
            url = word
    if url is None:
        return None
    path = url[len("$TESSERA"):].split("?")[0]
    return method or ("POST" if has_data else "GET"), path


def template_matches(template, path):
    pattern = re.sub(r"\\\{[^}]*\\\}", "[^/]+", re.escape(template))
    return re.fullmatch(pattern, path) is not None


def server_argv(words, bin_dir):
    if not words[0].startswith("build/bin/"):
        raise SystemExit(f"the server line starts with {words[0]}, expected build/bin/")
    argv = [os.path.join(bin_dir, words[0][len("build/bin/"):])] + words[1:]
    if argv[-1] == "&":
        argv.pop()
    if "--listen" not in argv:
        raise SystemExit("the server line has no --listen HOST:PORT")
    argv[argv.index("--listen") + 1] = "127.0.0.1:0"
    return argv


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--bin-dir", required=True)
    parser.add_argument("--source-dir", required=True)
    parser.add_argument("--work", required=True)
    args = parser.parse_args()
    with open(os.path.join(args.source_dir, "README.md")) as f:
        lines = block_lines(f.read())
    with open(os.path.join(args.source_dir, "api", "openapi.yaml")) as f:
        wanted = operations(f.read())

    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    env = dict(os.environ, TESSERA_KEY=TOKEN)
    server_line = None
    curls = []
    for number, line in lines:
        command, comment = split_comment(line)
        words = shlex.split(command)
        where = f"README.md:{number}"
        if words[0] == "export":
            names = {word.split("=")[0] for word in words[1:]}
            if names != VARIABLES:
                raise SystemExit(f"{where}: exports {sorted(names)}, expected {sorted(VARIABLES)}")
        elif words[0].endswith("/tessera-server"):
            if server_line:
                raise SystemExit(f"{where}: a second server line")
            server_line = words
        elif words[0] == "curl":
            m = re.match(r"(\d{3})\b", comment)
            if not m:
                raise SystemExit(f"{where}: no HTTP status first in the comment: {line}")
            curls.append((where, command, int(m.group(1)), request_of(words)))
        else:
            raise SystemExit(f"{where}: neither export, the server nor curl: {line}")
    if server_line is None:
        raise SystemExit("README.md: no build/bin/tessera-server line in the block")

    failures = []
    for method, template in wanted:
        if not any(r and r[0] == method and template_matches(template, r[1])
                   for _, _, _, r in curls):
            failures.append(f"{method} {template} (api/openapi.yaml) has no curl line")

    # The server line's variables take this test's values, as the curl lines do.
    expanded = [string.Template(word).substitute(env) for word in server_line]
    with TesseraServer(server_argv(expanded, args.bin_dir), args.work) as server:
        env["TESSERA"] = server.url[len("http://"):]
        server.wait_for_alive_nodes(1)
        for where, command, expected, _ in curls:
            run = subprocess.run(
                ["bash", "-c", f"{command} --max-time {CURL_SECONDS} -w '\\n%{{http_code}}\\n'"],
                cwd=args.work, env=env, capture_output=True, text=True,
                errors="replace", timeout=CURL_SECONDS + 5)
            got = run.stdout.rstrip("\n").split("\n")[-1]
            print(f"{where}: {got} {command}")
            if run.returncode != 0:
                failures.append(f"{where}: exit status {run.returncode}: {run.stderr.strip()}")
            elif got != str(expected):
                failures.append(f"{where}: HTTP {got}, the README says {expected}:\n"
                                f"  {command}\n  {run.stdout.strip()[:400]}")
        if failures and server.alive():
            failures.append("the server's log:\n" + server.log())
    if failures:
        raise SystemExit("\n".join(failures))
    print(f"{len(curls)} README examples answered as written; "
          f"{len(wanted)} operations of api/openapi.yaml each have one")


if __name__ == "__main__":
    main()
