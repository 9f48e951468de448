/*
 * coham wire format v1: the packets a simulator host exchanges with `coham serve` over UDP.
 * Little-endian; every packet ends with a CRC-32 (IEEE 802.3, as zlib's crc32) of the bytes
 * before it. docs/protocol.md explains the fields, the sequence rules and the watchdog.
 *
 * These structs are packed and describe the bytes on the wire on a little-endian host; on a
 * big-endian host convert each field. Hand-written (the server's Rust code in
 * crates/coham-serve/src/wire.rs is the reference); the sizes and offsets are checked below.
 */
#ifndef COHAM_WIRE_H
#define COHAM_WIRE_H

#include <stddef.h>
#include <stdint.h>

#define COHAM_WIRE_VERSION 1u
#define COHAM_WIRE_KIND_INPUT 1u
#define COHAM_WIRE_KIND_OUTPUT 2u
/* Set in status_flags by the server: no valid input for the watchdog time (the core is fed a
 * fault: it holds the last valid input, then ramps to the safe state). Bits 0-15 are the core's
 * flags (input_fault = 1 << 0, safe_ramp = 1 << 1, ...). */
#define COHAM_WIRE_FLAG_WATCHDOG (1u << 16)

#pragma pack(push, 1)
/* Host -> server, 48 bytes. */
typedef struct {
    char magic[4];            /* "COHM" */
    uint16_t version;         /* 1 */
    uint16_t kind;            /* 1 */
    uint32_t seq;             /* the host's sample counter; must increase (wrap-around allowed) */
    uint32_t flags;           /* 0 */
    double t_s;               /* host time [s] (recorded, not used for timing) */
    double nz_g;              /* aircraft normal load factor [G], +1 in level flight */
    double stick_pitch_lbf;   /* pitch stick force [lbf], + aft */
    uint32_t reserved;        /* 0 */
    uint32_t crc32;           /* of bytes 0-43 */
} CohamWireInput;

/* Server -> host/drive, 96 bytes. SI units: radians, rad/s, rad/s^2. */
typedef struct {
    char magic[4];                      /* "COHC" */
    uint16_t version;                   /* 1 */
    uint16_t kind;                      /* 2 */
    uint32_t seq;                       /* the server's counter */
    uint32_t in_seq;                    /* seq of the input sample this cycle used */
    uint32_t status_flags;              /* the core's flags | COHAM_WIRE_FLAG_WATCHDOG */
    uint32_t reserved0;                 /* 0 */
    double t_s;                         /* server time since start [s] */
    double theta_cabin_rad;             /* cabin tilt command */
    double cabin_rate_rad_s;
    double cabin_acc_rad_s2;
    double omega_centrifuge_rad_s;      /* arm rate command */
    double omega_dot_centrifuge_rad_s2;
    double mismatch_rad;                /* cabin minus true G alignment */
    double g_sim_g;                     /* simulator G-level */
    uint32_t reserved1;                 /* 0 */
    uint32_t crc32;                     /* of bytes 0-91 */
} CohamWireOutput;
#pragma pack(pop)

#if defined(__STDC_VERSION__) && __STDC_VERSION__ >= 201112L
_Static_assert(sizeof(CohamWireInput) == 48, "input packet is 48 bytes");
_Static_assert(offsetof(CohamWireInput, t_s) == 16, "input t_s at 16");
_Static_assert(offsetof(CohamWireInput, crc32) == 44, "input crc32 at 44");
_Static_assert(sizeof(CohamWireOutput) == 96, "output packet is 96 bytes");
_Static_assert(offsetof(CohamWireOutput, t_s) == 24, "output t_s at 24");
_Static_assert(offsetof(CohamWireOutput, crc32) == 92, "output crc32 at 92");
#endif

#endif /* COHAM_WIRE_H */
