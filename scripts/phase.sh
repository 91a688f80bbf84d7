# Sourced by the set-up and test scripts: `phase NAME COMMAND...` runs one step, printing its
# name before and its wall time after, so every run says where its time went.
phase() {
  local name=$1; shift
  local start=$SECONDS
  echo "== $name"
  "$@"
  echo "== $name: $((SECONDS - start)) s"
}
