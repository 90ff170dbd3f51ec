gelos_library(io
  SOURCES c3d.c c3d_patch.c motive_csv.c csv_wide.c prefault.c motive_patch.c trc.c qtm_tsv.c columns.c capture_rows.c wav.c htk_label.c json.c pca_model.c
          htk_param.c textgrid.c eaf.c hts_question.c manifest.c provenance.c
          tree.c voice.c htsvoice.c fullctx.c neutral.c
  PUBLIC_HEADERS gelos_c3d.h gelos_motive.h gelos_trc.h gelos_qtm.h gelos_columns.h gelos_wav.h gelos_htk.h gelos_json.h gelos_pca.h
                 gelos_htkparam.h gelos_textgrid.h gelos_eaf.h gelos_hts.h gelos_manifest.h
                 gelos_voice.h gelos_fullctx.h gelos_neutral.h gelos_provenance.h
  DEPS gelos::core
  PRIVATE_DEPS Threads::Threads)
