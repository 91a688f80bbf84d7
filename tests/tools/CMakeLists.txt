# Python side of the model runner (tools/): reference modules vs upstream goldens, converter,
# committed golden files, the reference trainer. Needs Debian's python3 with torch and h5py.
# HDC_EVAL_EXE lets the trainer tests read `hdc-eval synth` datasets (they skip without it).
add_test(NAME tools_python_reference
         COMMAND ${HDC_PYTHON3} -m unittest discover -s ${CMAKE_SOURCE_DIR}/tools/tests -v)
set_tests_properties(tools_python_reference PROPERTIES LABELS python TIMEOUT 900
                     ENVIRONMENT "OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1;HDC_EVAL_EXE=$<TARGET_FILE:hdc-eval>")
