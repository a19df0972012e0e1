# SPDX-License-Identifier: Apache-2.0
# Documentation checks: every relative link and #anchor in README.md and docs/*.md resolves
# (docs_test.py), and docs/make-pictures.sh makes every picture the docs show (pictures_test.sh).
add_test(NAME docs_links
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_links PROPERTIES TIMEOUT 30)
# The pictures need `meshadapt render` (library meshadapt_render, cairo; branch s4-render): registered once
# that library is part of the build (clients/ is configured before tests/).
if(TARGET meshadapt_render)
  add_test(NAME docs_pictures
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pictures_test.sh $<TARGET_FILE:meshadapt> ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/pictures)
  set_tests_properties(docs_pictures PROPERTIES TIMEOUT 120)
endif()
