# Reads a TextGrid and prints its tiers: "tiers N", then "name kind count"
# per tier (kind: intervals or points). Run: praat --run praat_tiers.praat FILE
form Check a TextGrid
    sentence path
endform
tg = Read from file: path$
n = Get number of tiers
writeInfoLine: "tiers ", n
for i to n
    name$ = Get tier name: i
    isint = Is interval tier: i
    if isint
        k = Get number of intervals: i
        appendInfoLine: name$, " intervals ", k
    else
        k = Get number of points: i
        appendInfoLine: name$, " points ", k
    endif
endfor
