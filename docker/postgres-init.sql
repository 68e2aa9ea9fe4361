-- MLflow uses the default database (mlflow); Prefect gets its own.
CREATE DATABASE prefect;
