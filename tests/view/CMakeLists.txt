# rigrecon-view in a real browser: the bridge on a recorded log, on 127.0.0.1 in a private network namespace,
# the page loaded in headless Chromium; the DOM must show the cameras, the trajectory and the latency plot.
if(RIGRECON_BUILD_TESTS AND RIGRECON_BUILD_TOOLS AND TARGET rigrecon-view)
  rigrecon_add_script_test(view_browser_test
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/view_browser_test.sh" $<TARGET_FILE:reconstruct_make_scene>
            $<TARGET_FILE:rigrecon-reconstruct> $<TARGET_FILE:rigrecon-view> "${PROJECT_BINARY_DIR}/view-test"
    LABELS "netns;e2e" TIMEOUT 180)
endif()
