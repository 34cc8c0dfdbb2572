# cmake -DEXAMPLE=... -DREADME=... -P readme_quotes_example.cmake: fails unless README quotes the example's
# main() word for word (from "int main(" to the end of the file).
file(READ "${EXAMPLE}" example)
file(READ "${README}" readme)
string(FIND "${example}" "int main(" start)
if(start LESS 0)
  message(FATAL_ERROR "${EXAMPLE}: no main()")
endif()
string(SUBSTRING "${example}" ${start} -1 body)
string(STRIP "${body}" body)
string(FIND "${readme}" "${body}" at)
if(at LESS 0)
  message(FATAL_ERROR "${README} does not quote main() of ${EXAMPLE}")
endif()
