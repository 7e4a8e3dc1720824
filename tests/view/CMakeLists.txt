# rigrecon-view in a real browser: the bridge on a recorded log, on 127.0.0.1 in a private network namespace,
# the page loaded in headless Chromium; the DOM must show the cameras, the trajectory and the latency plot.
if(RIGRECON_BUILD_TESTS AND RIGRECON_BUILD_TOOLS AND TARGET rigrecon-view)
  # nosan: libcivetweb (Debian's, not instrumented) runs its request threads on fixed 100 KiB stacks
  # (USE_STACK_SIZE 0x19000), and under ASan its own mg_printf/mg_send_http_error overflow them. Our code is
  # off those threads (view_server.h); view_state_test covers it under ASan.
  rigrecon_add_script_test(view_browser_test
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/view_browser_test.sh" $<TARGET_FILE:reconstruct_make_scene>
            $<TARGET_FILE:rigrecon-reconstruct> $<TARGET_FILE:rigrecon-view> "${PROJECT_BINARY_DIR}/view-test"
    LABELS "netns;e2e;nosan" TIMEOUT 180)
endif()
