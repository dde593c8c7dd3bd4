/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * Corpus replay for the fuzz targets: links with any tests/fuzz_*.c that
 * defines LLVMFuzzerTestOneInput, and feeds it every file named on the
 * command line, so `make check` runs the corpus without clang. With clang,
 * `make fuzz` links the same targets against libFuzzer instead.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int main(int argc, char **argv)
{
    static uint8_t buf[1 << 16];
    int n = 0;
    for (int i = 1; i < argc; i++) {
        FILE *f = fopen(argv[i], "rb");
        if (!f) {
            perror(argv[i]);
            return 1;
        }
        size_t len = fread(buf, 1, sizeof buf, f);
        fclose(f);
        LLVMFuzzerTestOneInput(buf, len);
        n++;
    }
    printf("replayed %d corpus file(s)\n", n);
    return 0;
}
