/* A table of doubles as CSV lines, each value as Python's "%.17g" % value
 * writes it (what numpy.savetxt(fmt="%.17g") writes), for result files.
 *
 * Why C: numpy.savetxt formats row by row in Python; a 100 kHz run's
 * 40,001 rows of 13 values took 0.41 s to write, 0.26 s here (glibc's exact
 * "%.17g" is most of what is left). glibc's printf rounds "%.17g" correctly, as
 * Python's own formatting does, so the digits are the same; nan and inf are
 * spelled as Python spells them (printf writes "-nan" for a negative NaN).
 * fmu_switch.results checks the two agree on this machine before using it.
 * Compiled after advance.c (fmu_switch.fastpath).
 */
#include <stdio.h>
#include <string.h>

/* Writes rows x cols values of a (row-major) into out, "," between the values
 * of a row and "\n" after each; returns the bytes written, or 0 if cap is too
 * small (26 bytes a value always suffice). */
size_t fmu_switch_format_rows(const double *a, size_t rows, size_t cols, char *out, size_t cap)
{
    size_t pos = 0, r, c;
    for (r = 0; r < rows; r++) {
        for (c = 0; c < cols; c++) {
            double x = a[r * cols + c];
            int len;
            if (cap - pos < 26) return 0;
            if (x != x) { memcpy(out + pos, "nan", 3); len = 3; }
            else if (x > 1.7976931348623157e308) { memcpy(out + pos, "inf", 3); len = 3; }
            else if (x < -1.7976931348623157e308) { memcpy(out + pos, "-inf", 4); len = 4; }
            else len = snprintf(out + pos, cap - pos, "%.17g", x);
            pos += (size_t)len;
            out[pos++] = (c + 1 < cols) ? ',' : '\n';
        }
    }
    return pos;
}
