#!/usr/bin/env bash
# Writes help2man's include file for stylefill(1): a COMMANDS section with every
# subcommand's --help, and the exit codes. usage: man-include.sh BINARY OUT
set -euo pipefail
bin=$1
out=$2
{
  echo "[COMMANDS]"
  for sub in $("$bin" --help | awk '/^Subcommands:/{s=1; next} s && /^  [a-z]/{print $1}'); do
    echo ".SS $sub"
    echo ".nf"
    "$bin" "$sub" --help | sed -e 's/\\/\\e/g' -e 's/^\./\\\&./' -e "s|^Usage: [^ ]*|Usage: stylefill|"
    echo ".fi"
  done
  echo "[EXIT STATUS]"
  echo "0 success, 1 failure (the message names the file, line and reason), 2 usage error, 130 interrupted (SIGINT or SIGTERM; the job is marked interrupted and a rerun resumes it)."
  echo "[FILES]"
  echo "The JSON Schemas and SQL DDL of the corpus, shard, provenance and transfer settings are installed in share/stylefill/schemas; the binary carries its own copy."
  echo "[SEE ALSO]"
  echo "README.md and docs/ in the source tree."
} > "$out"
