# Sourced by run.sh and run_scripted.sh: prepare_source REPO SRC [PATCH ...] extracts their
# Dribbling/ at e52059d from the git directory REPO into SRC (emptied first), applies
# e52059d.patch and then each further PATCH of this folder, and builds their mov.c for Octave.
prepare_source() {
  local repo=$1 src=$2 here
  shift 2
  here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
  rm -rf "$src"
  mkdir -p "$src"
  git --git-dir="$repo" archive e52059d Dribbling | tar -x -C "$src"
  local patch
  for patch in e52059d.patch "$@"; do (cd "$src" && patch -s -p1 < "$here/$patch"); done
  # Their MATLAB binaries of mov.c would shadow Octave's build of it.
  rm -f "$src"/Dribbling/mov.mex{a64,glx,w64}
  (cd "$src/Dribbling" && mkoctfile --mex mov.c >/dev/null)
}
