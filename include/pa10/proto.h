/* SPDX-License-Identifier: BSD-2-Clause */
/*
 * libpa10 protocol codec: the PA10 servo-driver payloads and the ARCNET
 * short-packet page, as pure functions over caller buffers.
 *
 * Every function here is pure: no state, no allocation, no I/O, thread-safe.
 * Encoders never write past `cap` and return the number of bytes written or
 * a negative pa10_err. Decoders never read past `len` and either decode the
 * whole input or return a negative pa10_err naming what is wrong; on error
 * the output structure is left unspecified.
 *
 * Payload layout (docs/protocol.md): byte 0 sequence number, byte 1 command
 * character, then big-endian data of even length.
 */
#ifndef PA10_PROTO_H
#define PA10_PROTO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <pa10/error.h>
#include <pa10/export.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Number of axis slots in every command and reply (S1 S2 S3 E1 E2 W1 W2). */
#define PA10_AXES 7

/** Sequence numbers count 0..PA10_SEQ_MAX and wrap. */
#define PA10_SEQ_MAX 0x7F

/** Command characters. */
#define PA10_CMD_START 'S'       /**< enter control mode */
#define PA10_CMD_CONTROL 'C'     /**< per-axis control command */
#define PA10_CMD_END 'E'         /**< leave control / brake-release mode */
#define PA10_CMD_BRAKE_FREE 'T'  /**< enter brake-release mode */
#define PA10_CMD_ALARM_CLEAR 'A' /**< clear one axis's alarm */

/** Payload lengths. */
#define PA10_LEN_SHORT 2        /**< S, E, T commands and their replies */
#define PA10_LEN_A 4            /**< A command */
#define PA10_LEN_C 46           /**< C command */
#define PA10_LEN_C_REPLY 74     /**< C reply, basic */
#define PA10_LEN_C_REPLY_EXT 84 /**< C reply with digital and analog inputs */
#define PA10_LEN_MAX 253        /**< largest ARCNET short-packet payload */

/** Command-word bits (per axis, C command). */
#define PA10_CW_BRAKE 0x0001u     /**< brake engaged */
#define PA10_CW_SERVO 0x0002u     /**< servo power on */
#define PA10_CW_TORQUE 0x0004u    /**< use the torque field (else the speed field) */
#define PA10_CW_DEADMAN 0x0008u   /**< dead-man switch monitoring */
#define PA10_CW_ALARM_ALL 0x0010u /**< an alarm on this axis stops all axes */

/** Command words libpa10 uses. */
#define PA10_WORD_SERVO_OFF 0x0001u /**< servo off, brake on (default servo-off word) */
#define PA10_WORD_HOLD 0x0003u      /**< servo on, brake on, speed 0 */
#define PA10_WORD_VELOCITY 0x0002u  /**< servo on, brake off, speed mode */

/** Axis status-word bits (C reply). */
#define PA10_AX_LIMIT_POS 0x0001u      /**< positive angle limit reached */
#define PA10_AX_LIMIT_NEG 0x0002u      /**< negative angle limit reached */
#define PA10_AX_UNCONTROLLABLE 0x4000u /**< servo uncontrollable */
#define PA10_AX_SERVO_OFF 0x8000u      /**< servo power off */

/** Comm-CPU ("master") status-word bits (C reply). Polarity as docs/protocol.md states. */
#define PA10_CPU_DEADMAN_CLOSED 0x0001u /**< dead-man switch closed (held) */
#define PA10_CPU_PSU_TEMP 0x0002u       /**< power-supply temperature */
#define PA10_CPU_100V_ON 0x0004u        /**< 100 V output on */
#define PA10_CPU_ESTOP_OPEN 0x0008u     /**< emergency-stop switch open (pressed) */
#define PA10_CPU_TEACH_CLOSED 0x1000u   /**< teaching switch closed */
#define PA10_CPU_LIMIT_OPEN 0x2000u     /**< limit switch open (tripped) */
#define PA10_CPU_UNCONTROLLABLE 0x4000u /**< uncontrollable */

/** The alarm code field of an axis or comm-CPU status word (bits 4..11), 0 = none. */
#define PA10_ALARM_CODE(word) ((unsigned)(((word) >> 4) & 0xFFu))
/** A status word's bits with the alarm code replaced by `code`. */
#define PA10_WITH_ALARM(word, code) \
    ((uint16_t)(((unsigned)(word) & ~0x0FF0u) | (((unsigned)(code) & 0xFFu) << 4)))

/** Axis alarm codes. */
#define PA10_ALARM_SHARED_MEMORY 0x01u
#define PA10_ALARM_EEPROM 0x02u
#define PA10_ALARM_CPU 0x05u
#define PA10_ALARM_VELOCITY_DEVIATION 0x06u
#define PA10_ALARM_RESOLVER_DEVIATION 0x07u
#define PA10_ALARM_POSITION_LIMIT 0x08u
#define PA10_ALARM_MOTOR_TORQUE 0x09u
#define PA10_ALARM_IPM 0x0Au
#define PA10_ALARM_BRAKE_SHORT 0x0Bu
#define PA10_ALARM_MOTOR_RESOLVER_SHORT 0x0Cu
#define PA10_ALARM_GEAR_RESOLVER_SHORT 0x0Du
#define PA10_ALARM_OVER_CURRENT 0x0Eu
#define PA10_ALARM_OVER_VELOCITY 0x0Fu
#define PA10_ALARM_UNKNOWN_CPU 0x10u
#define PA10_ALARM_ESTOP 0x11u
#define PA10_ALARM_DEADMAN 0x12u
#define PA10_ALARM_LIMIT_SWITCH 0x13u
#define PA10_ALARM_COMM_TIMEOUT 0xFFu

/** Comm-CPU alarm codes. */
#define PA10_CPU_ALARM_EEPROM 0x02u
#define PA10_CPU_ALARM_ARCNET_INIT 0x03u
#define PA10_CPU_ALARM_CPU 0x04u
#define PA10_CPU_ALARM_HOST_TIMEOUT 0x05u
#define PA10_CPU_ALARM_POWER_TEMP 0x06u
#define PA10_CPU_ALARM_100V 0x07u
#define PA10_CPU_ALARM_UNKNOWN 0x10u
#define PA10_CPU_ALARM_ESTOP 0x11u
#define PA10_CPU_ALARM_DEADMAN 0x12u
#define PA10_CPU_ALARM_LIMIT_SWITCH 0x13u

/** Units (docs/protocol.md §Units). */
#define PA10_ANGLE_COUNTS_PER_REV 819200
#define PA10_SPEED_COUNTS_PER_RAD_S 5000
#define PA10_TORQUE_COUNTS_RATED 4096
#define PA10_COUNT16_MAX 32767 /**< symmetric saturation; -32768 is never sent */

/** One axis slot of a C command. */
typedef struct pa10_axis_cmd {
    uint16_t word;  /**< command word, PA10_CW_* bits */
    int16_t torque; /**< torque command, counts */
    int16_t speed;  /**< speed command, counts */
} pa10_axis_cmd_t;

/** A C command. */
typedef struct pa10_cmd_c {
    uint8_t seq;
    pa10_axis_cmd_t axis[PA10_AXES];
    uint16_t trailer; /**< trailing word (comm-CPU flags / digital outputs) */
} pa10_cmd_c_t;

/** Any host command, as the servo side decodes it. */
typedef struct pa10_cmd {
    uint8_t seq;
    char cmd;         /**< 'S', 'C', 'E', 'T' or 'A' */
    uint16_t axis;    /**< 'A' only: the axis number as sent (1-based by default) */
    pa10_cmd_c_t c;   /**< 'C' only */
} pa10_cmd_t;

/** One axis slot of a C reply. */
typedef struct pa10_axis_reply {
    uint16_t status; /**< status word, PA10_AX_* bits and alarm code */
    int32_t angle;   /**< joint angle, counts */
    int16_t speed;   /**< current speed, counts */
    int16_t torque;  /**< current torque, counts */
} pa10_axis_reply_t;

/** A C reply. */
typedef struct pa10_reply_c {
    uint8_t seq;
    pa10_axis_reply_t axis[PA10_AXES];
    uint16_t cpu_status; /**< comm-CPU status word */
    bool has_inputs;     /**< true for the 84-byte form */
    uint16_t din;        /**< 8 digital inputs (84-byte form only) */
    uint16_t ain[4];     /**< 4 analog inputs (84-byte form only) */
} pa10_reply_c_t;

/* ---- host side: encode commands, decode replies ------------------------ */

/**
 * Encode a C command (46 bytes). Returns PA10_LEN_C, PA10_ENOSPC if cap is
 * smaller, PA10_EINVAL for NULL pointers or a sequence number above
 * PA10_SEQ_MAX.
 */
PA10_API int pa10_encode_c(uint8_t *buf, size_t cap, const pa10_cmd_c_t *cmd);

/**
 * Encode a two-byte command: S, E or T. Returns PA10_LEN_SHORT,
 * PA10_ENOSPC, PA10_ECMD for any other character, PA10_EINVAL for a NULL
 * buffer or seq above PA10_SEQ_MAX.
 */
PA10_API int pa10_encode_short(uint8_t *buf, size_t cap, uint8_t seq, char cmd);

/**
 * Encode an A command (alarm clear) for the axis number as it goes on the
 * wire (the caller applies the 1-based or 0-based convention). Returns
 * PA10_LEN_A, PA10_ENOSPC or PA10_EINVAL.
 */
PA10_API int pa10_encode_a(uint8_t *buf, size_t cap, uint8_t seq, uint16_t axis_number);

/**
 * Decode a C reply of exactly 74 or 84 bytes whose sequence number must be
 * `expect_seq`. Errors, checked in this order: PA10_EINVAL (NULL),
 * PA10_ESHORT (len < 2 or 2 <= len < 74), PA10_ECMD (byte 1 not 'C'),
 * PA10_ELONG (len > 84), PA10_ELENGTH (any length other than 74 or 84),
 * PA10_ESEQ (sequence number not echoed).
 */
PA10_API int pa10_decode_c_reply(const uint8_t *buf, size_t len, uint8_t expect_seq,
                                 pa10_reply_c_t *out);

/**
 * Check a reply to S, E, T (exactly 2 bytes) or A (2 bytes or longer, up
 * to PA10_LEN_MAX; extra bytes are ignored). Errors: PA10_EINVAL (NULL or
 * cmd not S/E/T/A), PA10_ESHORT, PA10_ECMD (command character differs),
 * PA10_ELONG, PA10_ESEQ.
 */
PA10_API int pa10_decode_short_reply(const uint8_t *buf, size_t len, uint8_t expect_seq,
                                     char cmd);

/* ---- servo side: decode commands, encode replies ----------------------- */

/**
 * Decode any host command. Lengths must be exact: 2 for S/E/T, 4 for A,
 * 46 for C. Errors: PA10_EINVAL (NULL), PA10_ESHORT (len < 2 or shorter
 * than its command needs), PA10_ECMD (unknown character), PA10_ELONG
 * (longer than its command allows), PA10_ELENGTH (odd data length).
 * Checked in this order: EINVAL, ESHORT (len < 2), ECMD, ELENGTH (any odd
 * len), then ESHORT/ELONG against the command's exact length.
 * Sequence numbers above PA10_SEQ_MAX are accepted and reported as sent.
 */
PA10_API int pa10_decode_cmd(const uint8_t *buf, size_t len, pa10_cmd_t *out);

/**
 * Encode a C reply: 74 bytes, or 84 when `r->has_inputs`. Returns the
 * length written, PA10_ENOSPC or PA10_EINVAL.
 */
PA10_API int pa10_encode_c_reply(uint8_t *buf, size_t cap, const pa10_reply_c_t *r);

/* ---- ARCNET short-packet page ----------------------------------------- */

#define PA10_PAGE_SIZE 256
#define PA10_NODE_HOST 0xFFu  /**< default host node id */
#define PA10_NODE_SERVO 0xFEu /**< default servo-driver node id */

/**
 * Lay a payload into a 256-byte short-packet page: SID, DID, COUNT =
 * 256 - n, payload at offset COUNT; the bytes between 3 and COUNT are
 * zeroed. Returns PA10_PAGE_SIZE, PA10_ENOSPC (cap < 256), PA10_EINVAL
 * (NULL), PA10_ELENGTH (n == 0 or n > PA10_LEN_MAX).
 */
PA10_API int pa10_page_encode(uint8_t *page, size_t cap, uint8_t sid, uint8_t did,
                              const uint8_t *payload, size_t n);

/**
 * Find the payload in a page. `len` must be PA10_PAGE_SIZE (PA10_ESHORT /
 * PA10_ELONG otherwise); COUNT must lie in 3..255 (PA10_ECOUNT); any NULL
 * pointer is PA10_EINVAL. On success
 * *payload points into `page` and *n = 256 - COUNT.
 */
PA10_API int pa10_page_decode(const uint8_t *page, size_t len, uint8_t *sid, uint8_t *did,
                              const uint8_t **payload, size_t *n);

/* ---- units ------------------------------------------------------------ */

/** Radians to angle counts, rounded to nearest; saturates at INT32_MIN+1..INT32_MAX; NaN → 0. */
PA10_API int32_t pa10_angle_to_counts(double rad);
/** Angle counts to radians. */
PA10_API double pa10_counts_to_angle(int32_t counts);
/** rad/s to speed counts, rounded to nearest, saturated to ±32767; NaN → 0. */
PA10_API int16_t pa10_speed_to_counts(double rad_s);
/** Speed counts to rad/s. */
PA10_API double pa10_counts_to_speed(int16_t counts);
/** N·m to torque counts for an axis of the given rated motor torque; rounded, saturated ±32767; NaN or rated <= 0 → 0. */
PA10_API int16_t pa10_torque_to_counts(double nm, double rated_nm);
/** Torque counts to N·m. */
PA10_API double pa10_counts_to_torque(int16_t counts, double rated_nm);

/* ---- status and alarm names (one table, src/proto.c) ------------------- */

/** Which status word a name lookup is about. */
typedef enum pa10_word_kind {
    PA10_WORD_AXIS = 0, /**< an axis status word */
    PA10_WORD_CPU = 1   /**< the comm-CPU status word */
} pa10_word_kind_t;

/**
 * The name of an alarm code ("over-velocity", "communication time-out"),
 * "none" for 0, or NULL for a code the table does not know.
 */
PA10_API const char *pa10_alarm_name(pa10_word_kind_t kind, unsigned code);

/**
 * Names of the flag bits set in a status word (alarm code field excluded),
 * in bit order, e.g. "positive limit", "servo power off". Writes up to `cap`
 * pointers to static strings and returns how many bits with a name are set
 * (which may exceed cap). Unnamed bits are skipped. `names` may be NULL
 * when cap is 0 (count only).
 */
PA10_API size_t pa10_status_names(pa10_word_kind_t kind, uint16_t word, const char **names,
                                  size_t cap);

#ifdef __cplusplus
}
#endif

#endif
