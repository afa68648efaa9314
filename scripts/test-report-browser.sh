#!/usr/bin/env bash
# Opens a jointrecon report in headless Chromium (Debian's `chromium`), takes a screenshot and
# checks that it is not blank and that the page requested no external resource.
#
#   scripts/test-report-browser.sh [BUILD_DIR] [REPORT_DIR]
#
# Without REPORT_DIR, the report of a short run written from ground truth is made by the report
# test (BUILD_DIR/bin/test_report, JR_REPORT_KEEP_DIR). Installs chromium and
# python3-matplotlib with apt-get when missing. Prints "N passed, N failed".
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
report="${2:-}"
work="$(mktemp -d /tmp/jr-report-browser.XXXXXX)"
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
check() {  # check NAME CONDITION-EXIT-CODE
  if [ "$2" -eq 0 ]; then passed=$((passed + 1)); echo "ok: $1"; else failed=$((failed + 1)); echo "FAIL: $1"; fi
}

need=()
command -v chromium > /dev/null || need+=(chromium)
/usr/bin/python3 -c 'import matplotlib, PIL' 2> /dev/null || need+=(python3-matplotlib python3-pil)
if [ ${#need[@]} -gt 0 ]; then
  echo "installing ${need[*]}"
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" > "$work/apt.log" 2>&1 \
    || { cat "$work/apt.log"; echo "0 passed, 1 failed"; exit 1; }
fi

if [ -z "$report" ]; then
  report="$work/report"
  JR_REPORT_KEEP_DIR="$report" "$build/bin/test_report" \
    --gtest_filter='ReportTest.RunReportReferencesOnlyValidNonBlankImages' > "$work/test.log" 2>&1 \
    || { cat "$work/test.log"; echo "0 passed, 1 failed"; exit 1; }
fi
index="$(cd "$report" && pwd)/index.html"
[ -f "$index" ] || { echo "no $index"; echo "0 passed, 1 failed"; exit 1; }

# 1. The HTML names no remote resource and forbids loading one.
! grep -Eiq '(src|href)="(https?:)?//' "$index"
check "index.html references no http(s):// or protocol-relative resource" $?
grep -q 'Content-Security-Policy' "$index"
check "index.html carries a Content-Security-Policy" $?

# 2. Screenshot with a fresh profile. Chromium's own traffic (updates, accounts) still shows up in
#    the net log, but always with initiator "not an origin"; a request the page makes carries the
#    page's origin ("null" for file://). Host resolution is disabled so nothing leaves the machine.
browse() {  # browse URL SHOT NETLOG
  timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-background-networking \
    --disable-component-update --no-first-run --disable-sync --disable-default-apps \
    --user-data-dir="$(mktemp -d "$work/profile.XXXXXX")" --log-net-log="$3" \
    --net-log-capture-mode=Default --host-resolver-rules='MAP * ~NOTFOUND' \
    --window-size=1280,2400 --virtual-time-budget=5000 --hide-scrollbars \
    --screenshot="$2" "$1" > "$work/chromium.log" 2>&1 || true
}
page_requests() {  # page_requests NETLOG: prints the page's non-local requests, exit 1 if any
  /usr/bin/python3 - "$1" << 'PY'
import json, sys
text = open(sys.argv[1]).read()
try:
    log = json.loads(text)
except ValueError:  # a log cut short at exit: close it
    log = json.loads(text.rstrip().rstrip(",") + "]}")
start_job = log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
bad = set()
for e in log.get("events", []):
    p = e.get("params", {})
    if e.get("type") != start_job or "url" not in p:
        continue
    if p.get("initiator", "") == "not an origin":  # the browser's own request
        continue
    if not p["url"].startswith(("file:", "data:", "about:", "chrome:", "blob:")):
        bad.add(p["url"])
print("page requests outside the report: %s" % (sorted(bad) or "none"))
sys.exit(1 if bad else 0)
PY
}
shot="$work/screenshot.png"
netlog="$work/netlog.json"
browse "file://$index" "$shot" "$netlog"
[ -s "$shot" ]
check "chromium wrote a screenshot" $?
if [ -s "$shot" ]; then
  /usr/bin/python3 - "$shot" << 'PY'
import sys
from PIL import Image, ImageStat
im = Image.open(sys.argv[1]).convert("L")
var = ImageStat.Stat(im).var[0]
print("screenshot %dx%d, pixel variance %.1f" % (im.size[0], im.size[1], var))
sys.exit(0 if var > 50 else 1)
PY
  check "screenshot is not blank" $?
  if [ -n "${JR_SCREENSHOT_OUT:-}" ]; then cp "$shot" "$JR_SCREENSHOT_OUT"; echo "screenshot: $JR_SCREENSHOT_OUT"; fi
fi
[ -s "$netlog" ] && page_requests "$netlog"
check "the report page requested no external resource (net log)" $?

# 3. Control: the same check must catch a page that does load a remote image.
mkdir -p "$work/control"
echo '<!DOCTYPE html><html><body><img src="http://report-check.invalid/x.png"></body></html>' \
  > "$work/control/index.html"
browse "file://$work/control/index.html" "$work/control.png" "$work/control.json"
! page_requests "$work/control.json" > /dev/null
check "control: a page with a remote image is caught" $?
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
