/**
 * @file starcal.h
 * @brief starcal: in-field recalibration of a star sensor from its own star images and a
 * strapdown gyro. This umbrella header is the whole public C API.
 *
 * Conventions (frames, units, camera model) are those of docs/conventions.md. Every
 * context is caller-owned; the library has no globals, never allocates, and two sensor
 * heads can run side by side with two sets of contexts.
 */
#ifndef STARCAL_H
#define STARCAL_H

#include "starcal_status.h"
#include "starcal_config.h"
#include "starcal_math.h"
#include "starcal_camera.h"
#include "starcal_types.h"
#include "starcal_catalog.h"
#include "starcal_centroid.h"
#include "starcal_attitude.h"
#include "starcal_identify.h"
#include "starcal_gyro.h"
#include "starcal_window.h"
#include "starcal_lm.h"
#include "starcal_calib.h"
#include "starcal_acfn.h"
#include "starcal_sensor.h"

/** Library version. */
#define STARCAL_VERSION_MAJOR 0
#define STARCAL_VERSION_MINOR 1
#define STARCAL_VERSION_PATCH 0

#endif /* STARCAL_H */
