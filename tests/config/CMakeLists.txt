flatfloor_test(test_field_table SOURCES test_field_table.cpp DEPS flatfloor_config GTest::gmock
               LABELS unit)
