# Reports (issue 8): eval + the OSMesa point renderer + OpenCV overlays; charts by scripts/plot.py
# (python3-matplotlib), embedded here so that an installed binary needs no source tree.
jr_add_module(NAME report DEPS jr_eval jr_render jr_io jr_geometry jr_core jr_dep_opencv)
set(_plot ${CMAKE_SOURCE_DIR}/scripts/plot.py)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_plot})
file(READ ${_plot} JR_PLOT_SCRIPT)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/plot_script.inc
     CONTENT "// Generated from scripts/plot.py by eval/report/CMakeLists.txt.\nstatic const char kPlotScript[] = R\"jrplot(@JR_PLOT_SCRIPT@)jrplot\";\n"
     @ONLY)
target_include_directories(jr_report PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
