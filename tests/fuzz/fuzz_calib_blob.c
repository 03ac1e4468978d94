// libFuzzer: the stored-calibration blob parser. A refused blob leaves the installed
// (factory) model byte-identical; an accepted one saves back to the same bytes.
#include "fuzz_common.h"
#include "starcal_calib.h"

static starcal_calib_t g_cal;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    starcal_camera_t cam;
    const starcal_camera_params_t p = {511.5, 511.5, 25.5, 0.0, 0.0, 0.0, 0.0};
    FZ_REQUIRE(starcal_camera_init(&cam, 1024u, 1024u, 0.00645, 0.00645, &p) == STARCAL_OK);
    starcal_calib_model_t factory;
    memset(&factory, 0, sizeof factory);
    factory.camera = cam;
    factory.q_sg[0] = 1.0;
    FZ_REQUIRE(starcal_calib_init(&g_cal, &factory) == STARCAL_OK);
    starcal_calib_model_t before;
    starcal_calib_model_t after;
    FZ_REQUIRE(starcal_calib_installed(&g_cal, &before) == STARCAL_OK);
    const starcal_status_t st = starcal_calib_load(&g_cal, data, size);
    FZ_REQUIRE(starcal_calib_installed(&g_cal, &after) == STARCAL_OK);
    if (st != STARCAL_OK) {
        FZ_REQUIRE(st == STARCAL_ERR_CALIB_BLOB || st == STARCAL_ERR_NULL);
        FZ_REQUIRE(memcmp(&before, &after, sizeof before) == 0);
        return 0;
    }
    uint8_t out[STARCAL_CALIB_BLOB_SIZE];
    size_t len = 0;
    FZ_REQUIRE(starcal_calib_save(&g_cal, out, sizeof out, &len) == STARCAL_OK);
    FZ_REQUIRE(len == size && memcmp(out, data, len) == 0);
    return 0;
}
