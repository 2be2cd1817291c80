/* How steady this machine's cores are: eight independent integer multiply-add chains, in registers
 * only (no memory traffic, nothing shared between cores), timed alone and with a copy on the other
 * core. The same work should take the same time every run; where it does not, the host's other
 * tenants set the spread of every timing taken here, and two-thread speed-ups are bounded by it.
 *
 *   cc -O2 -o /tmp/core_steadiness benches/core_steadiness.c
 *   taskset -c 0 /tmp/core_steadiness
 *   taskset -c 0 /tmp/core_steadiness & taskset -c 1 /tmp/core_steadiness; wait
 */
#include <stdint.h>
#include <stdio.h>
#include <time.h>

int main(void) {
    uint64_t a = 1, b = 2, c = 3, d = 4, e = 5, f = 6, g = 7, h = 8;
    struct timespec start, end;
    clock_gettime(CLOCK_MONOTONIC, &start);
    for (long i = 0; i < 1500000000L; i++) {
        a = a * 3 + 1, b = b * 5 + 1, c = c * 7 + 1, d = d * 9 + 1;
        e = e * 11 + 1, f = f * 13 + 1, g = g * 15 + 1, h = h * 17 + 1;
    }
    clock_gettime(CLOCK_MONOTONIC, &end);
    uint64_t sum = a + b + c + d + e + f + g + h;
    printf("%.3f s (checksum %llu)\n", (double)(end.tv_sec - start.tv_sec) + 1e-9 * (double)(end.tv_nsec - start.tv_nsec),
           (unsigned long long)sum);
    return 0;
}
