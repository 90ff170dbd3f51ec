# Reads a TextGrid and prints every interval of its interval tiers as
# "TIER START END TEXT" (times with 9 decimals, the text in brackets).
# Run: praat --run praat_intervals.praat FILE
form Read a TextGrid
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
        for j to k
            t0 = Get start time of interval: i, j
            t1 = Get end time of interval: i, j
            text$ = Get label of interval: i, j
            appendInfoLine: name$, " ", fixed$(t0, 9), " ", fixed$(t1, 9), " [", text$, "]"
        endfor
    endif
endfor
