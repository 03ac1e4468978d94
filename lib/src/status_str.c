// Host-only text for status codes (excluded from firmware builds to save flash).
#include "starcal_status.h"

#include <stddef.h>

typedef struct {
    starcal_status_t code;
    const char *text;
} status_text_t;

static const status_text_t k_texts[] = {
    {STARCAL_OK, "ok"},
    {STARCAL_IN_PROGRESS, "in progress"},
    {STARCAL_ERR_NULL, "NULL pointer argument"},
    {STARCAL_ERR_RANGE, "argument out of range"},
    {STARCAL_ERR_NONFINITE, "non-finite input value"},
    {STARCAL_ERR_STATE, "call not allowed in the current state"},
    {STARCAL_ERR_CAPACITY, "capacity exceeded"},
    {STARCAL_ERR_NOT_INIT, "context not initialised"},
    {STARCAL_ERR_CONFIG, "invalid configuration"},
    {STARCAL_ERR_MATH_NOT_POSDEF, "matrix not positive definite"},
    {STARCAL_ERR_MATH_SINGULAR, "matrix singular"},
    {STARCAL_ERR_MATH_NOT_CONVERGED, "iteration did not converge"},
    {STARCAL_ERR_MATH_DEGENERATE, "degenerate vector or quaternion"},
    {STARCAL_ERR_CAMERA_BEHIND, "direction behind the camera"},
    {STARCAL_ERR_CAMERA_NO_CONVERGE, "inverse distortion did not converge"},
    {STARCAL_ERR_CAMERA_PARAMS, "camera parameters not physical"},
    {STARCAL_ERR_CATALOG_MAGIC, "catalogue blob: bad magic"},
    {STARCAL_ERR_CATALOG_VERSION, "catalogue blob: unsupported version"},
    {STARCAL_ERR_CATALOG_SIZE, "catalogue blob: inconsistent size"},
    {STARCAL_ERR_CATALOG_CRC, "catalogue blob: CRC mismatch"},
    {STARCAL_ERR_CATALOG_NOT_FOUND, "catalogue: star not found"},
    {STARCAL_ERR_CATALOG_CORRUPT, "catalogue blob: inconsistent content"},
    {STARCAL_ERR_CENTROID_FRAME, "centroid: invalid frame view"},
    {STARCAL_ERR_IDENTIFY_TOO_FEW, "identify: too few spots"},
    {STARCAL_ERR_ATTITUDE_TOO_FEW, "attitude: fewer than two vector pairs"},
    {STARCAL_ERR_ATTITUDE_DEGENERATE, "attitude: degenerate geometry"},
    {STARCAL_ERR_GYRO_TIME, "gyro: time not increasing"},
    {STARCAL_ERR_GYRO_GAP, "gyro: gap longer than allowed"},
    {STARCAL_ERR_GYRO_SATURATED, "gyro: rate saturated"},
    {STARCAL_ERR_GYRO_OUT_OF_SPAN, "gyro: time outside the sampled span"},
    {STARCAL_ERR_WINDOW_CLOSED, "window: closed"},
    {STARCAL_ERR_WINDOW_FULL, "window: capacity reached"},
    {STARCAL_ERR_WINDOW_TIME, "window: frame time not after the previous frame"},
    {STARCAL_ERR_LM_NO_PARAMS, "lm: no free parameter"},
    {STARCAL_ERR_CALIB_NOT_READY, "calib: no result ready"},
    {STARCAL_ERR_CALIB_REJECTED, "calib: result rejected by acceptance gates"},
    {STARCAL_ERR_SENSOR_TOO_FEW_FRAMES, "sensor: fewer than two frames in the window"},
    {STARCAL_ERR_SENSOR_PENDING_FULL, "sensor: too many frames waiting for gyro data"},
    {STARCAL_ERR_CALIB_BLOB, "calib: stored calibration blob corrupt"},
};

const char *starcal_status_str(starcal_status_t status)
{
    for (size_t i = 0; i < sizeof k_texts / sizeof k_texts[0]; ++i) {
        if (k_texts[i].code == status) {
            return k_texts[i].text;
        }
    }
    return "unknown status";
}
