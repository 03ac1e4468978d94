# The end-to-end program's dataset as C arrays (included by host.cmake and firmware.cmake).
# STARCAL_FW_E2E_FRAMES picks the frames FIRST:LAST:STEP of paper_sample (RESULTS.md
# explains the choice: every other frame spans the three rotation axes of the sample).
set(STARCAL_FW_E2E_FRAMES "0:449:2" CACHE STRING
    "paper_sample frames FIRST:LAST:STEP compiled into fw_e2e (host and firmware)")
find_program(STARCAL_PYTHON3 python3 REQUIRED)
set(SC_FW_E2E_DATASET ${PROJECT_SOURCE_DIR}/tests/data/samples/paper_sample)
set(SC_FW_E2E_GEN ${CMAKE_CURRENT_LIST_DIR}/gen_fw_dataset.py)

# sc_fw_e2e_dataset(<out_c>): rule generating the dataset source.
function(sc_fw_e2e_dataset out_c)
  add_custom_command(OUTPUT ${out_c}
    COMMAND ${STARCAL_PYTHON3} ${SC_FW_E2E_GEN} --dataset ${SC_FW_E2E_DATASET}
            --frames ${STARCAL_FW_E2E_FRAMES} --out ${out_c}
    DEPENDS ${SC_FW_E2E_GEN} ${SC_FW_E2E_DATASET}/sensor.json ${SC_FW_E2E_DATASET}/frames.csv
            ${SC_FW_E2E_DATASET}/centroids.csv ${SC_FW_E2E_DATASET}/gyro.csv
    COMMENT "Compiling paper_sample frames ${STARCAL_FW_E2E_FRAMES} into C arrays"
    VERBATIM)
endfunction()
