#!/usr/bin/env bash
# The physics tutorials end in a check against their closed-form targets;
# run each (short versions where the full one is long) in a scratch copy.
. "$(dirname "$0")/../lib.sh"
scratch
for t in settlingSphere voidfraction; do
    if [ ! -x "$REPO/tutorials/$t/Allrun" ]; then
        not_ok "tutorials/$t is there" "expected $REPO/tutorials/$t/Allrun"
        continue
    fi
    cp -r "$REPO/tutorials/$t" "$SCRATCH/$t"
    if out=$("$SCRATCH/$t/Allrun" 2>&1) && n=$(grep -c '^ok' <<< "$out"); then
        ok "tutorials/$t: $n checks against closed form"
    else
        not_ok "tutorials/$t" "$(tail -8 <<< "$out")"
    fi
    grep '^ok\|^FAILED' <<< "$out" | sed 's/^/    /'
done
finish
