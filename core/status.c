/* Status codes and their texts. The switch has no default so the compiler
 * flags a code without a text (-Wswitch), and tests/test_core.c walks them. */
#include "gelos_core.h"

const char *gelos_status_str(gelos_status st)
{
    switch (st) {
    case GELOS_OK:
        return "success";
    case GELOS_ERR_NOMEM:
        return "out of memory";
    case GELOS_ERR_OVERFLOW:
        return "size overflow";
    case GELOS_ERR_IO:
        return "input/output error";
    case GELOS_ERR_NOT_FOUND:
        return "not found";
    case GELOS_ERR_FORMAT:
        return "malformed input";
    case GELOS_ERR_TRUNCATED:
        return "input truncated";
    case GELOS_ERR_UNSUPPORTED:
        return "unsupported feature";
    case GELOS_ERR_RANGE:
        return "value out of range";
    case GELOS_ERR_INVALID:
        return "invalid argument or data";
    case GELOS_ERR_NUMERIC:
        return "numerical failure";
    case GELOS_ERR_DEPENDENCY:
        return "third-party library failure";
    case GELOS_ERR_CANCELLED:
        return "cancelled";
    case GELOS_ERR_BUSY:
        return "in use by another process";
    case GELOS_ERR_STALE:
        return "made from inputs that have changed";
    }
    return "unknown status";
}

const char *gelos_version(void)
{
    return GELOS_VERSION_STRING;
}
