#!/usr/bin/env bash
# Makes the Ed25519 key pairs that sign policy weights and checkpoints end to end
# (common/weights/weights_signature.h), the config's signing.key_directory. deploy/launch.sh,
# deploy/run.sh and the Slurm job call it for every run that names no key; make-identities.sh
# calls it for the DDS Security material.
#
# Usage: deploy/security/make-weights-keys.sh DIR [--force]
#   --force  make new pairs even where DIR has them (otherwise an existing pair is kept, so a
#            relaunched run still verifies the checkpoints it signed before)
#
# Writes:
#   DIR/learner/weights-key.pem            signs every weights blob and the learner's checkpoints
#   DIR/weights-pub.pem                    the public key every receiver trusts
#   DIR/modelserver/checkpoint-key.pem     signs the model server's own checkpoints (it must not
#   DIR/modelserver/checkpoint-pub.pem     hold the learner's key), and verifies them
# Private keys are mode 0600 in 0700 folders from the moment they exist.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
dir=""
force=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --force) force=1 ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "make-weights-keys.sh: unknown option '$1'" >&2; exit 2 ;;
    *) [[ -z $dir ]] || { echo "make-weights-keys.sh: one DIR only" >&2; exit 2; }; dir="$1" ;;
  esac
  shift
done
[[ -n $dir ]] || { usage >&2; exit 2; }

# Makes the pair PRIVATE / PUBLIC unless both exist (or --force).
make_pair() {
  local private="$1" public="$2"
  if [[ $force -eq 0 && -s $private && -s $public ]]; then return 0; fi
  mkdir -p "$(dirname "$private")" "$(dirname "$public")"
  chmod 700 "$(dirname "$private")"
  (umask 077 && openssl genpkey -algorithm ed25519 -out "$private.tmp" 2>/dev/null)
  openssl pkey -in "$private.tmp" -pubout -out "$public.tmp" 2>/dev/null
  chmod 644 "$public.tmp"
  mv -f "$private.tmp" "$private"
  mv -f "$public.tmp" "$public"
}

mkdir -p "$dir"
make_pair "$dir/learner/weights-key.pem" "$dir/weights-pub.pem"
make_pair "$dir/modelserver/checkpoint-key.pem" "$dir/modelserver/checkpoint-pub.pem"
