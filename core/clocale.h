/* gelos — the C locale for the calling thread (private to gelos_core).
 *
 * gelos_clocale_enter installs the C locale for the calling thread only
 * (uselocale) and returns 1 with the thread's previous locale in *old, or 0
 * when no C locale object could be made (then nothing changed and the
 * caller must cope with the current locale). gelos_clocale_leave(old)
 * restores it. Pairs nest. */
#ifndef GELOS_CLOCALE_H
#define GELOS_CLOCALE_H

#include <locale.h>

int gelos_clocale_enter(locale_t *old);
void gelos_clocale_leave(locale_t old);

#endif
