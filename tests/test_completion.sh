#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The bash completion of anc (`anc --bash-completion`, installed as
# share/bash-completion/completions/anc) against the CLI's help texts: at
# `anc <TAB>` it offers exactly the subcommands that `anc --help` lists; at
# `anc SUB --<TAB>` every option that `anc SUB --help` lists; an option with a
# fixed set of values completes to that set. Drives the completion function
# the way bash does (COMP_WORDS, COMP_CWORD, then COMPREPLY).
# Usage: tests/test_completion.sh ANC_BINARY
set -uo pipefail
anc=$1
script=$(mktemp)
trap 'rm -f "$script"' EXIT
"$anc" --bash-completion >"$script" || { echo "FAIL: anc --bash-completion"; exit 1; }
# shellcheck disable=SC1090
source "$script"
complete -p anc >/dev/null || { echo "FAIL: the script registers no completion for anc"; exit 1; }
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# complete WORD...: COMPREPLY for the command line "WORD..." with the cursor
# on the last word, sorted, one per line.
complete_line() {
  COMP_WORDS=("$@")
  COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
  COMPREPLY=()
  _anc
  printf '%s\n' "${COMPREPLY[@]}" | sort -u
}

# The subcommands of the help text: the names under "Subcommands:".
subs=$("$anc" --help | awk '/^Subcommands:/ {on = 1; next} on && /^  [a-z]/ {print $1}' | sort -u)
[ -n "$subs" ] || fail "anc --help lists no subcommands"
got=$(complete_line anc "" | grep -v '^-')
[ "$got" = "$subs" ] || fail "anc <TAB>: got [$(echo $got)], the help lists [$(echo $subs)]"
[ "$(complete_line anc pro)" = "process" ] || fail "anc pro<TAB> does not give process"
complete_line anc -- | grep -qx -- --version || fail "anc --<TAB> lacks --version"

for sub in $subs; do
  # Long options at the start of a help line: "  --config TEXT ..." or "  -h,--help".
  want=$("$anc" "$sub" --help | grep -oE '^  (-[a-zA-Z],)?--[a-z0-9-]+' | sed 's/.*,//; s/^ *//' | sort -u)
  got=$(complete_line anc "$sub" --)
  missing=$(comm -23 <(echo "$want") <(echo "$got"))
  [ -z "$missing" ] || fail "anc $sub --<TAB> lacks: $(echo $missing)"
done

if echo "$subs" | grep -qx process; then
  want=$("$anc" process --help | grep -oE -- '--format TEXT:\{[^}]*\}' | sed 's/.*{//; s/}//; s/,/\n/g' | sort -u)
  got=$(complete_line anc process --format "")
  [ -n "$want" ] && [ "$got" = "$want" ] || fail "anc process --format <TAB>: got [$(echo $got)], want [$(echo $want)]"
fi
if ((fails)); then
  echo "test_completion: $fails failure(s)"
  exit 1
fi
echo "test_completion: $(echo "$subs" | wc -l) subcommands and their options complete as the help lists them"
