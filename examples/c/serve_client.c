/*
 * A minimal simulator host for `coham serve` (lockstep): sends a G profile as wire-format v1
 * packets over UDP, checks every answer (size, magic, checksum, the input it answers, finite
 * commands), and checks that a corrupted packet gets no answer.
 *
 * Build and run: `make c-serve-example` (starts the server, runs this, stops the server).
 * Usage: serve_client SERVER_PORT CLIENT_PORT    exit status 0 when every check passes.
 */
#include <arpa/inet.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include "coham_wire.h"

/* CRC-32 (IEEE, reflected, as zlib's crc32), bit by bit: small and obviously right. */
static uint32_t crc32(const void *data, size_t n) {
    const unsigned char *p = data;
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return ~c;
}

static int failures = 0;
static void check(int ok, const char *what) {
    if (!ok) {
        fprintf(stderr, "FAIL: %s\n", what);
        failures++;
    }
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: serve_client SERVER_PORT CLIENT_PORT\n");
        return 2;
    }
    check(crc32("123456789", 9) == 0xCBF43926u, "crc32 check value");
    int fd = socket(AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in me = {0}, srv = {0};
    me.sin_family = srv.sin_family = AF_INET;
    me.sin_addr.s_addr = srv.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    me.sin_port = htons((uint16_t)atoi(argv[2]));
    srv.sin_port = htons((uint16_t)atoi(argv[1]));
    if (fd < 0 || bind(fd, (struct sockaddr *)&me, sizeof me) != 0) {
        perror("bind");
        return 2;
    }
    struct timeval tv = {1, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);

    const int n = 2000; /* 20 s at 100 Hz: up to 5 G and back */
    double peak_g = 0;
    for (int i = 0; i < n; i++) {
        double t = 0.01 * i;
        CohamWireInput in = {{'C', 'O', 'H', 'M'}, COHAM_WIRE_VERSION, COHAM_WIRE_KIND_INPUT, (uint32_t)(i + 1), 0,
                             t, 1.0 + 2.0 * (1.0 - cos(t * 0.6)), 0.0, 0, 0};
        in.crc32 = crc32(&in, offsetof(CohamWireInput, crc32));
        if (i == n / 4) { /* a control packet (release: nothing to release): never answered */
            CohamWireControl ctl = {{'C', 'O', 'H', 'M'}, COHAM_WIRE_VERSION, COHAM_WIRE_KIND_CONTROL, 0,
                                    COHAM_WIRE_CONTROL_RELEASE, 0.0, 0.0, 0.0, 0, 0};
            ctl.crc32 = crc32(&ctl, offsetof(CohamWireControl, crc32));
            sendto(fd, &ctl, sizeof ctl, 0, (struct sockaddr *)&srv, sizeof srv);
        }
        if (i == n / 2) { /* a corrupted copy first: it must get no answer */
            CohamWireInput bad = in;
            bad.nz_g += 1.0;
            sendto(fd, &bad, sizeof bad, 0, (struct sockaddr *)&srv, sizeof srv);
        }
        sendto(fd, &in, sizeof in, 0, (struct sockaddr *)&srv, sizeof srv);
        CohamWireOutput out;
        ssize_t got = recv(fd, &out, sizeof out, 0);
        check(got == (ssize_t)sizeof out, "an answer of 96 bytes");
        if (got != (ssize_t)sizeof out) break;
        check(memcmp(out.magic, "COHC", 4) == 0 && out.version == 1 && out.kind == 2, "output header");
        check(out.crc32 == crc32(&out, offsetof(CohamWireOutput, crc32)), "output checksum");
        check(out.in_seq == in.seq, "answers the sample just sent (the corrupted one got none)");
        check(isfinite(out.theta_cabin_rad) && isfinite(out.omega_centrifuge_rad_s) && isfinite(out.g_sim_g),
              "finite commands");
        check((out.status_flags & (COHAM_WIRE_FLAG_TIME_FAULT | COHAM_WIRE_FLAG_STOPPING)) == 0,
              "the host's time stamps pass the server's check; no stop");
        if (out.g_sim_g > peak_g) peak_g = out.g_sim_g;
    }
    check(peak_g > 1.8, "the profile's G reached the simulator");
    close(fd);
    if (failures) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    printf("C serve client: %d samples answered, peak simulator G %.2f; all checks passed\n", n, peak_g);
    return 0;
}
