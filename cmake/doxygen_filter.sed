# Doxygen input filter. The headers write sizes as #V×3, #F (libigl's convention); in a doc
# comment Doxygen would take the # for a link, so it is escaped there. Preprocessor lines and
# code stay as they are.
/^[[:space:]]*#/!{
  /\/\/[\/!]/s/#\([A-Za-z]\)/\\#\1/g
}
