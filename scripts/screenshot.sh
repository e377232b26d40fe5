#!/bin/sh
# Render an emsc HTML report (emsc run --report, emsc gap/identify --report)
# to a PNG in headless Chromium, to look at it as a user would.
#   scripts/screenshot.sh REPORT.html OUT.png [HEIGHT_PX]
# Needs Debian's `chromium` package (apt-get install chromium).
set -eu
page=$1
out=$2
height=${3:-4200}
case $page in
  /*) url="file://$page" ;;
  *) url="file://$(pwd)/$page" ;;
esac
chromium --headless --no-sandbox --disable-gpu --hide-scrollbars \
  --window-size=1100,"$height" --screenshot="$out" "$url" 2>/dev/null
echo "$out"
