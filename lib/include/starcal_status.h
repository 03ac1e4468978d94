/**
 * @file starcal_status.h
 * @brief The single table of starcal status codes.
 *
 * `STARCAL_OK` is 0. Every failure is negative and lives in a block of 100 per module, so a
 * telemetry value alone names the module that raised it (as in cFE's `cfe_error.h`).
 * Outcomes that are not failures (LM stop reasons, match counts) are in result structs,
 * never here. Codes are never renumbered; new ones are appended inside their block.
 */
#ifndef STARCAL_STATUS_H
#define STARCAL_STATUS_H

#include <stdint.h>

/** Status returned by every fallible starcal function. */
typedef int32_t starcal_status_t;

#if defined(__GNUC__) || defined(__clang__)
/** Callers must look at a returned status. */
#define STARCAL_WUR __attribute__((warn_unused_result))
#else
#define STARCAL_WUR
#endif

/* ---- success ---------------------------------------------------------------------- */
#define STARCAL_OK 0                   /**< Success. */
#define STARCAL_IN_PROGRESS 1          /**< Not a failure: bounded step done, call again. */

/* ---- common, -1 .. -99 ------------------------------------------------------------- */
#define STARCAL_ERR_NULL (-1)          /**< A required pointer argument was NULL. */
#define STARCAL_ERR_RANGE (-2)         /**< An argument is outside its documented range. */
#define STARCAL_ERR_NONFINITE (-3)     /**< An input value is NaN or infinite. */
#define STARCAL_ERR_STATE (-4)         /**< Call not allowed in the context's current state. */
#define STARCAL_ERR_CAPACITY (-5)      /**< A caller buffer or compile-time capacity is too small. */
#define STARCAL_ERR_NOT_INIT (-6)      /**< The context was never initialised (or was corrupted). */
#define STARCAL_ERR_CONFIG (-7)        /**< A configuration field is invalid. */

/* ---- math, -100 .. -199 ------------------------------------------------------------ */
#define STARCAL_ERR_MATH_NOT_POSDEF (-100)   /**< Cholesky: matrix not positive definite. */
#define STARCAL_ERR_MATH_SINGULAR (-101)     /**< Matrix numerically singular. */
#define STARCAL_ERR_MATH_NOT_CONVERGED (-102) /**< Iterative kernel hit its iteration bound. */
#define STARCAL_ERR_MATH_DEGENERATE (-103)   /**< Zero-length vector or quaternion. */

/* ---- camera, -200 .. -299 ---------------------------------------------------------- */
#define STARCAL_ERR_CAMERA_BEHIND (-200)     /**< Direction has s_z <= 0: not imaged. */
#define STARCAL_ERR_CAMERA_NO_CONVERGE (-201) /**< Inverse distortion did not converge. */
#define STARCAL_ERR_CAMERA_PARAMS (-202)     /**< Camera parameters non-physical. */

/* ---- catalog, -300 .. -399 --------------------------------------------------------- */
#define STARCAL_ERR_CATALOG_MAGIC (-300)     /**< Blob magic mismatch. */
#define STARCAL_ERR_CATALOG_VERSION (-301)   /**< Unsupported blob format version. */
#define STARCAL_ERR_CATALOG_SIZE (-302)      /**< Blob length inconsistent with its header. */
#define STARCAL_ERR_CATALOG_CRC (-303)       /**< Blob CRC-32 mismatch. */
#define STARCAL_ERR_CATALOG_NOT_FOUND (-304) /**< No star with that identifier. */
#define STARCAL_ERR_CATALOG_CORRUPT (-305)   /**< Blob CRC correct but its content inconsistent. */

/* ---- centroid, -400 .. -499 -------------------------------------------------------- */
#define STARCAL_ERR_CENTROID_FRAME (-400)    /**< Frame view invalid (size, stride, depth). */

/* ---- identify, -500 .. -599 -------------------------------------------------------- */
#define STARCAL_ERR_IDENTIFY_TOO_FEW (-500)  /**< Too few spots to attempt identification. */

/* ---- attitude, -600 .. -699 -------------------------------------------------------- */
#define STARCAL_ERR_ATTITUDE_TOO_FEW (-600)  /**< Fewer than two vector pairs. */
#define STARCAL_ERR_ATTITUDE_DEGENERATE (-601) /**< Vector pairs collinear: attitude unobservable. */

/* ---- gyro, -700 .. -799 ------------------------------------------------------------ */
#define STARCAL_ERR_GYRO_TIME (-700)         /**< Sample time not after the previous one. */
#define STARCAL_ERR_GYRO_GAP (-701)          /**< Gap between samples longer than allowed. */
#define STARCAL_ERR_GYRO_SATURATED (-702)    /**< Rate above the configured saturation limit. */
#define STARCAL_ERR_GYRO_OUT_OF_SPAN (-703)  /**< Requested time not covered by the samples. */

/* ---- window, -800 .. -899 ---------------------------------------------------------- */
#define STARCAL_ERR_WINDOW_CLOSED (-800)     /**< Window already closed; no more data taken. */
#define STARCAL_ERR_WINDOW_FULL (-801)       /**< Capacity reached; window closed. */
#define STARCAL_ERR_WINDOW_TIME (-802)       /**< Frame time not after the previous frame's. */

/* ---- lm, -900 .. -999 -------------------------------------------------------------- */
#define STARCAL_ERR_LM_NO_PARAMS (-900)      /**< No free parameter to estimate. */

/* ---- calib, -1000 .. -1099 --------------------------------------------------------- */
#define STARCAL_ERR_CALIB_NOT_READY (-1000)  /**< No finished result to read or accept. */
#define STARCAL_ERR_CALIB_REJECTED (-1001)   /**< accept refused: a gate failed; model unchanged. */
#define STARCAL_ERR_CALIB_BLOB (-1002)       /**< Stored calibration blob corrupt or wrong size. */

/* ---- sensor (on-board pipeline), -1100 .. -1199 ----------------------------------- */
#define STARCAL_ERR_SENSOR_TOO_FEW_FRAMES (-1100) /**< Window has < 2 frames: nothing to solve. */
#define STARCAL_ERR_SENSOR_PENDING_FULL (-1101)   /**< Frames waiting for gyro data overflowed. */

#ifdef __cplusplus
extern "C" {
#endif

/**
 * @brief Text for a status code (host builds only; compiled out of firmware).
 * @param status any value; unknown values give "unknown status".
 * @return a static NUL-terminated string, never NULL. Re-entrant.
 */
const char *starcal_status_str(starcal_status_t status);

#ifdef __cplusplus
}
#endif

#endif /* STARCAL_STATUS_H */
