#!/bin/sh
# Every EAF gelos exported is well-formed XML with the tiers face, head and
# flags, one TIME_SLOT per distinct time (every slot with a value, no value
# twice), annotations referring to existing
# slots, and its media linked; validated against ELAN's schema when a copy
# of EAFv3.0.xsd is at $GELOS_EAF_XSD or /usr/share/elan/EAFv3.0.xsd.
# usage: eaf_check.sh CORPUS
set -u
corpus=$1
if ! command -v xmllint > /dev/null 2>&1; then
    echo "skipped: xmllint not installed (Debian package 'libxml2-utils')"
    exit 77
fi
xsd=${GELOS_EAF_XSD:-/usr/share/elan/EAFv3.0.xsd}
n=0
fail=0
for e in "$corpus"/annotations/*.eaf; do
    [ -f "$e" ] || continue
    utt=$(basename "$e" .eaf)
    if ! xmllint --noout "$e"; then
        echo "FAIL $utt: not well-formed"
        fail=1
        continue
    fi
    tiers=$(xmllint --xpath 'string-join(//TIER/@TIER_ID, ",")' "$e" 2>/dev/null ||
            xmllint --xpath '//TIER/@TIER_ID' "$e" | tr -d ' ' | sed 's/TIER_ID=//g; s/"//g' | paste -sd, -)
    tiers=$(echo "$tiers" | tr '\n' ',' | sed 's/,*$//')
    slots=$(xmllint --xpath 'count(//TIME_SLOT)' "$e")
    valued=$(xmllint --xpath 'count(//TIME_SLOT[@TIME_VALUE])' "$e")
    # the values themselves, each once: a repeated time is one slot too many
    distinct=$(xmllint --xpath '//TIME_SLOT/@TIME_VALUE' "$e" | tr ' ' '\n' |
               sed -n 's/.*TIME_VALUE="\([^"]*\)".*/\1/p' | sort -u | grep -c .)
    face=$(xmllint --xpath 'count(//TIER[@TIER_ID="face"]//ALIGNABLE_ANNOTATION)' "$e")
    head=$(xmllint --xpath 'count(//TIER[@TIER_ID="head"]//ALIGNABLE_ANNOTATION)' "$e")
    bad_refs=0
    for ref in $(xmllint --xpath '//ALIGNABLE_ANNOTATION/@TIME_SLOT_REF1|//ALIGNABLE_ANNOTATION/@TIME_SLOT_REF2' "$e" |
                 tr ' ' '\n' | sed -n 's/.*="\(.*\)"/\1/p' | sort -u); do
        c=$(xmllint --xpath "count(//TIME_SLOT[@TIME_SLOT_ID=\"$ref\"])" "$e")
        [ "$c" = 1 ] || bad_refs=$((bad_refs + 1))
    done
    media=$(xmllint --xpath 'string(//MEDIA_DESCRIPTOR/@RELATIVE_MEDIA_URL)' "$e")
    want_face=$(grep -c . "$corpus/hts/face/labels/mono/$utt.lab")
    want_head=$(grep -c . "$corpus/hts/head/labels/mono/$utt.lab")
    if [ "$tiers" != "face,head,flags" ] || [ "$face" != "$want_face" ] || [ "$head" != "$want_head" ] ||
       [ "$bad_refs" -ne 0 ] || [ "$slots" != "$valued" ] || [ "$slots" != "$distinct" ] ||
       [ "$media" != "./$utt.wav" ] ||
       [ ! -f "$corpus/annotations/$utt.wav" ]; then
        echo "FAIL $utt: tiers '$tiers', face $face/$want_face, head $head/$want_head, slots $slots" \
             "($valued with a value, $distinct distinct values), bad slot refs $bad_refs, media '$media'"
        fail=1
    else
        echo "ok $utt: tiers $tiers, $slots time slots, face $face, head $head, media $media"
    fi
    if [ -f "$xsd" ]; then
        if xmllint --noout --schema "$xsd" "$e"; then
            echo "ok $utt: valid against $xsd"
        else
            fail=1
        fi
    fi
    n=$((n + 1))
done
[ -f "$xsd" ] || echo "note: ELAN's EAFv3.0.xsd not found (set GELOS_EAF_XSD); schema validation not run"
if [ "$n" -eq 0 ]; then
    echo "FAIL: no EAF in $corpus/annotations"
    exit 1
fi
echo "$n EAF files checked"
exit $fail
