#!/usr/bin/env bash
# Every shell script of the repository passes shellcheck at severity "warning" (errors and
# warnings fail the test; info and style notes are printed by hand: shellcheck SCRIPT).
# Scripts: *.sh and files whose first line is a sh/bash shebang (e.g. .ci/run), as git lists
# them (tracked and not ignored), else found under the folder.
#   tests/shellcheck.sh REPO_DIR      exit 0 clean, 1 findings, 77 (ctest SKIP) no shellcheck
set -euo pipefail
repo=${1:?usage: shellcheck.sh REPO_DIR}
cd "$repo"
command -v shellcheck > /dev/null || { echo "SKIP: shellcheck not installed (tools/setup.sh installs it)"; exit 77; }

if git rev-parse --is-inside-work-tree > /dev/null 2>&1; then
  list() { git ls-files -z --cached --others --exclude-standard; }
else
  list() { find . -path ./.git -prune -o -path './build*' -prune -o -type f -print0; }
fi
scripts=()
while IFS= read -r -d '' f; do
  [ -f "$f" ] || continue
  case ${f##*/} in
    *.sh) scripts+=("$f") ;;
    *.*) ;;   # other extensions: not shell
    *) head -c 64 "$f" 2> /dev/null | head -1 | grep -qE '^#!.*[/ ](ba)?sh( |$)' && scripts+=("$f") ;;
  esac
done < <(list)
[ ${#scripts[@]} -gt 0 ] || { echo "FAIL: no shell scripts found in $repo"; exit 1; }

echo "shellcheck $(shellcheck --version | sed -n 's/^version: //p'): ${#scripts[@]} scripts"
# -x -P SCRIPTDIR: follow sourced files named by '# shellcheck source=' relative to each script.
if shellcheck -x -P SCRIPTDIR --severity=warning "${scripts[@]}"; then
  echo "PASS: ${#scripts[@]} scripts clean at severity warning"
else
  echo "FAIL: shellcheck findings above"; exit 1
fi
