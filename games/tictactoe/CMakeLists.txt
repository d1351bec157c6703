add_library(tabula_tictactoe STATIC tictactoe.cc)
target_link_libraries(tabula_tictactoe PUBLIC tabula_engine)

tabula_test(tictactoe_test SOURCES tictactoe_test.cc LIBS tabula_tictactoe)
