# recorder scripts are installed as-is (see logger/README.md)
