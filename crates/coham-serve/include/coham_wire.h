/*
 * coham wire format v1: the packets a simulator host exchanges with `coham serve` over UDP.
 * Little-endian; every packet ends with a CRC-32 (IEEE 802.3, as zlib's crc32) of the bytes
 * before it. docs/protocol.md explains the fields, the sequence rules, the time check, the
 * state machine (soft stop, resume, faults) and the watchdog.
 *
 * Still version 1: the soft-stop flag, the control packet (kind 3) and status bits 17-23 use
 * only room version 1 left (the input's flags word had to be 0; a new kind; the server's bits);
 * a host that sends flags = 0 and no control packets sees no change.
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
#define COHAM_WIRE_KIND_CONTROL 3u

/* Input flags: bit 0 asks for a soft stop while set (the platform ramps to the safe state and
 * holds; cleared, it ramps back into cueing). Other bits must be 0. */
#define COHAM_WIRE_INPUT_STOP (1u << 0)

/* Control commands (CohamWireControl.command). */
#define COHAM_WIRE_CONTROL_STOP 1u        /* latch a soft stop (as SIGUSR1) */
#define COHAM_WIRE_CONTROL_RELEASE 2u     /* release it (as SIGUSR2) */
#define COHAM_WIRE_CONTROL_START_STATE 3u /* before the first sample: where the drive is */

/* Status bits set by the server (bits 0-15 are the core's: input_fault = 1 << 0,
 * safe_ramp = 1 << 1, ..., time_fault = 1 << 14). */
#define COHAM_WIRE_FLAG_WATCHDOG (1u << 16)      /* internal clock: no valid input: a fault */
#define COHAM_WIRE_FLAG_TIME_FAULT (1u << 17)    /* lockstep: t_s not advancing by dt: a fault */
#define COHAM_WIRE_FLAG_STOP_REQUEST (1u << 18)  /* a soft stop is asked for */
#define COHAM_WIRE_FLAG_STOPPING (1u << 19)      /* ramping to the safe state */
#define COHAM_WIRE_FLAG_STOPPED (1u << 20)       /* at rest at the baseline, input safe */
#define COHAM_WIRE_FLAG_RESUMING (1u << 21)      /* ramping back into cueing (and the start) */
#define COHAM_WIRE_FLAG_RATE_LEARNING (1u << 22) /* --rate-hz auto, rate not yet known */
#define COHAM_WIRE_FLAG_REPEAT (1u << 23)        /* time fault: the last command again */

#pragma pack(push, 1)
/* Host -> server, 48 bytes. */
typedef struct {
    char magic[4];            /* "COHM" */
    uint16_t version;         /* 1 */
    uint16_t kind;            /* 1 */
    uint32_t seq;             /* the host's sample counter; must increase (wrap-around allowed) */
    uint32_t flags;           /* COHAM_WIRE_INPUT_STOP or 0 */
    double t_s;               /* simulation time [s]; lockstep: must advance by dt per sample */
    double nz_g;              /* aircraft normal load factor [G], +1 in level flight */
    double stick_pitch_lbf;   /* pitch stick force [lbf], + aft */
    uint32_t reserved;        /* 0 */
    uint32_t crc32;           /* of bytes 0-43 */
} CohamWireInput;

/* Operator or host -> server, 48 bytes: the input's layout with kind 3. */
typedef struct {
    char magic[4];                  /* "COHM" */
    uint16_t version;               /* 1 */
    uint16_t kind;                  /* 3 */
    uint32_t seq;                   /* any */
    uint32_t command;               /* COHAM_WIRE_CONTROL_* */
    double zero;                    /* 0 */
    double omega_centrifuge_rad_s;  /* START_STATE: the drive's arm rate; else 0 */
    double theta_cabin_rad;         /* START_STATE: the drive's cabin angle; else 0 */
    uint32_t reserved;              /* 0 */
    uint32_t crc32;                 /* of bytes 0-43 */
} CohamWireControl;

/* Server -> host/drive, 96 bytes. SI units: radians, rad/s, rad/s^2. */
typedef struct {
    char magic[4];                      /* "COHC" */
    uint16_t version;                   /* 1 */
    uint16_t kind;                      /* 2 */
    uint32_t seq;                       /* the server's counter */
    uint32_t in_seq;                    /* seq of the input sample this cycle used */
    uint32_t status_flags;              /* the core's flags | COHAM_WIRE_FLAG_* */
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
_Static_assert(sizeof(CohamWireControl) == 48, "control packet is 48 bytes");
_Static_assert(offsetof(CohamWireControl, command) == 12, "control command at 12");
_Static_assert(offsetof(CohamWireControl, omega_centrifuge_rad_s) == 24, "control omega at 24");
_Static_assert(sizeof(CohamWireOutput) == 96, "output packet is 96 bytes");
_Static_assert(offsetof(CohamWireOutput, t_s) == 24, "output t_s at 24");
_Static_assert(offsetof(CohamWireOutput, crc32) == 92, "output crc32 at 92");
#endif

#endif /* COHAM_WIRE_H */
