# An annotator's correction made in Praat itself: the start of the first
# laugh (the first "B" interval of tier "face", not the first interval) is
# moved later by `shift` seconds (boundary removed, the merged interval
# relabelled, a boundary inserted at the new time), and the TextGrid is
# saved by Praat as a text file and, with a note beyond ASCII on the
# flags tier (so not in ASCII), as a short text file. Prints the new
# boundary time. Run: praat --run praat_edit.praat IN OUT_TEXT OUT_SHORT SHIFT
form Move a boundary
    sentence in
    sentence out_text
    sentence out_short
    real shift 0.1
endform
tg = Read from file: in$
n = Get number of tiers
face = 0
for i to n
    name$ = Get tier name: i
    if name$ = "face"
        face = i
    endif
endfor
if face = 0
    exitScript: "no tier face"
endif
k = Get number of intervals: face
b = 0
for j from 2 to k
    text$ = Get label of interval: face, j
    if b = 0 and text$ = "B"
        b = j
    endif
endfor
if b = 0
    exitScript: "no B interval after the first"
endif
left$ = Get label of interval: face, b - 1
t = Get start time of interval: face, b
tend = Get end time of interval: face, b
if t + shift >= tend
    exitScript: "the laugh is too short to move its start"
endif
Remove left boundary: face, b
Set interval text: face, b - 1, left$
Insert boundary: face, t + shift
Set interval text: face, b, "B"
Save as text file: out_text$
# a note beyond ASCII and Latin-1 on the flags tier: Praat saves UTF-16
# (or UTF-8, by its text-writing preference)
for i to n
    name$ = Get tier name: i
    if name$ = "flags"
        Set interval text: i, 1, "γέλως"
    endif
endfor
Save as short text file: out_short$
writeInfoLine: fixed$(t + shift, 9)
