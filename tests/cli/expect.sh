# Shared by the CLI tests of issue 13 (test_exit_codes.sh, test_output_paths.sh,
# test_full_disk.sh); sourced after `work` (a scratch folder) and `fail MESSAGE` are defined.
# expect CODE PATTERN -- COMMAND...: exit code CODE within $expect_seconds (default 60) s and
# stderr matching the extended regex PATTERN ("" = any); a failure shows the first
# $expect_shown (default 400) bytes of stderr. stdout is in $work/out, stderr in $work/err.
expect() {
  local code=$1 pattern=$2
  shift 3
  timeout "${expect_seconds:-60}" "$@" >"$work/out" 2>"$work/err"
  local rc=$?
  if [ "$rc" != "$code" ]; then
    fail "exit $rc (wanted $code): $* :: $(head -c "${expect_shown:-400}" "$work/err")"
  elif [ -n "$pattern" ] && ! grep -Eq -- "$pattern" "$work/err"; then
    fail "stderr lacks /$pattern/: $* :: $(head -c "${expect_shown:-400}" "$work/err")"
  fi
}
