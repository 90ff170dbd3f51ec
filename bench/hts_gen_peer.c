/* The peer of 'gelos generate --voice' for bench_generate.sh: Debian's
 * libHTSEngine (API 1.10) generating the parameters of a label file — state
 * sequence, then parameter sequence (MLPG, GV where the voice has it) —
 * without its vocoder, each stream saved as hts_engine -om/-of writes it
 * (native float32 frames, an MSD stream's unvoiced frames as -1e10). The
 * parameters are read from the engine's parameter streams (HTS_PStreamSet,
 * public in HTS_engine.h): HTS_Engine_save_generated_parameter reads the
 * vocoder's copy, which only the waveform step fills.
 * usage: hts_gen_peer VOICE LABELS OUT_PREFIX [-vp]
 * writes OUT_PREFIX.<stream index> for every stream. */
#include <stdio.h>
#include <string.h>

#include <HTS_engine.h>

int main(int argc, char **argv)
{
    HTS_Engine e;
    char *voices[1];
    size_t s;
    int rc = 0;
    if (argc < 4 || (argc == 5 && strcmp(argv[4], "-vp") != 0) || argc > 5) {
        fprintf(stderr, "usage: hts_gen_peer VOICE LABELS OUT_PREFIX [-vp]\n");
        return 2;
    }
    voices[0] = argv[1];
    HTS_Engine_initialize(&e);
    if (HTS_Engine_load(&e, voices, 1) != TRUE) {
        fprintf(stderr, "hts_gen_peer: %s: cannot load the voice\n", argv[1]);
        HTS_Engine_clear(&e);
        return 1;
    }
    HTS_Engine_set_phoneme_alignment_flag(&e, argc == 5 ? TRUE : FALSE);
    if (HTS_Engine_generate_state_sequence_from_fn(&e, argv[2]) != TRUE ||
        HTS_Engine_generate_parameter_sequence(&e) != TRUE) {
        fprintf(stderr, "hts_gen_peer: %s: generation failed\n", argv[2]);
        HTS_Engine_clear(&e);
        return 1;
    }
    for (s = 0; s < e.pss.nstream && !rc; s++) {
        const HTS_PStream *ps = &e.pss.pstream[s];
        char path[4096];
        size_t t, k, voiced = 0;
        FILE *f;
        snprintf(path, sizeof path, "%s.%zu", argv[3], s);
        if (!(f = fopen(path, "wb"))) {
            perror(path);
            rc = 1;
            break;
        }
        for (t = 0; t < e.pss.total_frame; t++)
            for (k = 0; k < ps->vector_length; k++) {
                float v = -1e10f;
                if (!ps->msd_flag)
                    v = (float)ps->par[t][k];
                else if (ps->msd_flag[t])
                    v = (float)ps->par[voiced][k];
                fwrite(&v, sizeof v, 1, f);
                if (ps->msd_flag && ps->msd_flag[t] && k + 1 == ps->vector_length)
                    voiced++;
            }
        if (fclose(f) != 0) {
            perror(path);
            rc = 1;
        }
    }
    HTS_Engine_refresh(&e);
    HTS_Engine_clear(&e);
    return rc;
}
