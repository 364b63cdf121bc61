# ctest fixture: runs `psmc paper` once into DIR for every PaperEndToEnd test (tests/test_paper.cpp
# reads DIR/out, DIR/stdout.txt and the exit status DIR/status.txt). Always succeeds: the
# tests judge the result. Usage: cmake -DCLI=... -DDIR=... -P run_paper_once.cmake
file(REMOVE_RECURSE "${DIR}")
file(MAKE_DIRECTORY "${DIR}")
execute_process(COMMAND "${CLI}" paper --out "${DIR}/out" OUTPUT_FILE "${DIR}/stdout.txt" ERROR_FILE "${DIR}/stderr.txt"
                RESULT_VARIABLE status)
file(WRITE "${DIR}/status.txt" "${status}")
